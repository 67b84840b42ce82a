"""`GraphClient.matched`: the probe that runs before a call which must not be repeated."""

import threading
import time

from rclpy.executors import SingleThreadedExecutor
from std_srvs.srv import Trigger

from sarathi_core.event_processor.node import EventProcessor
from sarathi_core.ros.graph import GraphClient


def test_a_running_component_is_matched_and_an_absent_one_is_not_and_no_probe_client_stays(context):
    node = EventProcessor(context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        with GraphClient("sarathi_cli_matched_test") as graph:
            before = len(list(graph.node.clients))
            assert graph.matched("/sarathi/event_processor", timeout_s=20.0)
            began = time.monotonic()
            assert not graph.matched("/sarathi/no_such_component", timeout_s=0.5)
            assert time.monotonic() - began < 2.0  # an absent server costs its timeout only
            assert len(list(graph.node.clients)) == before  # each probe's client is destroyed again
            probed, probe = [], graph.matched
            graph.matched = lambda name, timeout_s: probed.append(name) or probe(name, timeout_s)
            reset, absent = "/sarathi/reset", "/sarathi/no_such_component/reset"
            graph.settle("/sarathi/event_processor", Trigger, reset)
            graph.settle("/sarathi/event_processor", Trigger, reset)  # remembered once matched: no probe
            graph.settle("/sarathi/no_such_component", Trigger, absent, timeout_s=0.3)
            graph.settle("/sarathi/no_such_component", Trigger, absent, timeout_s=0.3)  # not matched: again
            assert probed == ["/sarathi/event_processor"] + ["/sarathi/no_such_component"] * 2
    finally:
        executor.shutdown(timeout_sec=1.0)
        spinner.join(timeout=2.0)
        node.destroy_node()
