"""The component framework inside a real (in-process) lifecycle node.

Uses the estimator component with plugin distributions written to a temporary
site directory: selection, run-time switching, errors, parameter checks, settings;
and the command processor for what every action server does with a goal it cannot serve.
"""

import threading
import time

import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter

from plugin_dists import make_distribution
from sarathi_core.command_processor.node import CommandProcessor
from sarathi_core.component import EVENTS_QOS, EVENTS_TOPIC
from sarathi_core.estimator.node import Estimator
from sarathi_core.event_processor.node import EventProcessor
from sarathi_core.framework.errors import ErrorCode, NotReadyError
from sarathi_core.framework.status import Activity
from sarathi_core.ros.actions import ActionClient
from sarathi_msgs.action import MoveTo
from sarathi_msgs.msg import ComponentStatus, Event

GROUP = "sarathi.estimators"

PLUGIN = """
from sarathi_core.estimator.interface import EstimatorPlugin
from sarathi_core.framework.parameters import ParameterSpec
CALLS = []
class {cls}(EstimatorPlugin):
    interface_version = 1
    parameters = (ParameterSpec("gain", 1.0, "Gain.", min_value=0.0, max_value=10.0),)
    def configure(self, context):
        super().configure(context)
        CALLS.append(("{cls}", "configure", context.parameters["gain"]))
    def activate(self):
        CALLS.append(("{cls}", "activate"))
    def shutdown(self):
        CALLS.append(("{cls}", "shutdown"))
    def on_parameter_changed(self, name, value):
        CALLS.append(("{cls}", "changed", name, value))
    def update(self, sample):
        return sample
"""


@pytest.fixture
def plugins(site, tmp_path, monkeypatch):
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    make_distribution(site, "alphapkg", GROUP, {"alpha": PLUGIN.format(cls="Alpha")})
    make_distribution(site, "betapkg", GROUP, {"beta": PLUGIN.format(cls="Beta")})
    return site


def make(context, cls=Estimator, **parameters):
    overrides = [Parameter(k, value=v) for k, v in parameters.items()]
    return cls(context=context, parameter_overrides=overrides)


def calls(name):
    import importlib

    return importlib.import_module(f"{name}pkg_plugins").CALLS


def set_param(node, name, value):
    return node.set_parameters([Parameter(name, value=value)])[0]


def test_plugin_is_chosen_by_parameter(plugins, context):
    node = make(context, plugin="alpha", **{"alpha.gain": 3.0})
    try:
        node.trigger_configure()
        assert node.lifecycle_state[1] == "inactive"
        assert type(node.plugin).__name__ == "Alpha"
        assert ("Alpha", "configure", 3.0) in calls("alpha")
        status = node.status()
        assert status.plugin == "alpha" and status.plugin_loaded
        assert {"alpha", "beta", "kalman"} <= set(status.available_plugins)
    finally:
        node.destroy_node()


def test_switching_plugin_on_an_active_idle_component_reloads_it(plugins, context):
    node = make(context, plugin="alpha")
    try:
        node.trigger_configure()
        node.trigger_activate()
        assert node.is_active
        result = set_param(node, "plugin", "beta")
        assert result.successful, result.reason
        assert type(node.plugin).__name__ == "Beta"
        assert ("Beta", "activate") in calls("beta")
        assert ("Alpha", "shutdown") in calls("alpha")
        assert node.has_parameter("beta.gain") and not node.has_parameter("alpha.gain")
        assert node.status().plugin == "beta" and node.state.activity == Activity.IDLE
    finally:
        node.destroy_node()


def test_unknown_plugin_is_refused_and_the_old_one_keeps_working(plugins, context):
    node = make(context, plugin="alpha")
    try:
        node.trigger_configure()
        result = set_param(node, "plugin", "gamma")
        assert not result.successful
        assert "no plugin 'gamma'" in result.reason and "alpha, beta" in result.reason
        assert type(node.plugin).__name__ == "Alpha" and node.param("plugin") == "alpha"
    finally:
        node.destroy_node()


def test_missing_plugin_in_config_gives_an_error_state_listing_available(plugins, context):
    node = make(context, plugin="nosuch")
    try:
        node.trigger_configure()
        assert node.lifecycle_state[1] == "unconfigured"
        status = node.status()
        assert status.activity == ComponentStatus.ERROR
        assert status.last_error.val == ErrorCode.UNKNOWN_PLUGIN
        assert "available: alpha, beta" in status.last_error.message
        assert "plugin" in status.last_error.hint
        with pytest.raises(NotReadyError, match="unconfigured"):
            node.require_plugin()
        # put it right at run time, then configure again
        assert set_param(node, "plugin", "beta").successful
        node.trigger_configure()
        assert node.lifecycle_state[1] == "inactive" and type(node.plugin).__name__ == "Beta"
        assert node.status().last_error.val == ErrorCode.SUCCESS
    finally:
        node.destroy_node()


def test_a_distribution_installed_after_start_is_found_on_reload(plugins, context):
    node = make(context, plugin="alpha")
    try:
        node.trigger_configure()
        make_distribution(plugins, "gammapkg", GROUP, {"gamma": PLUGIN.format(cls="Gamma")})
        result = set_param(node, "plugin", "gamma")
        assert result.successful, result.reason
        assert type(node.plugin).__name__ == "Gamma"
    finally:
        node.destroy_node()


def test_switching_is_refused_while_busy(plugins, context):
    node = make(context, plugin="alpha")
    try:
        node.trigger_configure()
        node.trigger_activate()
        with node.busy("estimating"):
            result = set_param(node, "plugin", "beta")
        assert not result.successful and "busy" in result.reason
        assert type(node.plugin).__name__ == "Alpha"
    finally:
        node.destroy_node()


def test_out_of_range_and_wrong_type_are_rejected_with_a_reason(plugins, context):
    node = make(context, plugin="alpha")
    try:
        node.trigger_configure()
        result = set_param(node, "alpha.gain", 11.0)
        assert not result.successful and "10" in result.reason
        result = set_param(node, "alpha.gain", "loud")
        assert not result.successful and "type" in result.reason.lower()
        assert node.param("alpha.gain") == 1.0
        assert set_param(node, "alpha.gain", 2.5).successful
        assert ("Alpha", "changed", "gain", 2.5) in calls("alpha")
    finally:
        node.destroy_node()


def test_bad_config_values_are_reported_and_defaults_used(plugins, context):
    node = make(context, EventProcessor, event_log_size=3, status_period_s="fast")
    try:
        assert node.param("event_log_size") == 1000 and node.param("status_period_s") == 1.0
        kinds = [e.type for e in node._events]
        assert kinds.count("config_value_rejected") == 2
    finally:
        node.destroy_node()


def test_run_time_changes_are_remembered_across_a_restart(plugins, context, tmp_path):
    node = make(context, plugin="alpha")
    node.trigger_configure()
    assert set_param(node, "plugin", "beta").successful
    assert set_param(node, "beta.gain", 7.5).successful
    node.destroy_node()

    again = make(context)  # no overrides: only the settings file knows
    try:
        assert again.param("plugin") == "beta"
        again.trigger_configure()
        assert again.param("beta.gain") == 7.5
        assert ("Beta", "configure", 7.5) in calls("beta")
        settings = (tmp_path / "state" / "settings" / "estimator.yaml").read_text()
        assert "beta.gain: 7.5" in settings and "plugin: beta" in settings
    finally:
        again.destroy_node()


def test_settings_do_not_record_defaults(plugins, context, tmp_path):
    node = make(context, plugin="alpha")
    node.trigger_configure()
    node.destroy_node()
    assert not (tmp_path / "state" / "settings" / "estimator.yaml").exists()


def test_a_goal_that_fails_is_answered_with_its_code_and_is_an_event_too(context, tmp_path, monkeypatch):
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    node = make(context, CommandProcessor)  # unconfigured: a goal cannot be served
    caller = rclpy.create_node("goal_caller", context=context)
    seen: list[Event] = []
    caller.create_subscription(Event, EVENTS_TOPIC, seen.append, EVENTS_QOS)
    executor = MultiThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(caller)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        client = ActionClient(caller, MoveTo, "/sarathi/move_to")
        assert client.wait_for_server(timeout_sec=10.0)
        done, answer = threading.Event(), {}
        client.send_goal_async(MoveTo.Goal()).add_done_callback(
            lambda f: (
                f.result()
                .get_result_async()
                .add_done_callback(lambda r: (answer.update(result=r.result().result), done.set()))
            )
        )
        assert done.wait(10.0)
        assert answer["result"].error_code.val == ErrorCode.NOT_READY
        deadline = time.monotonic() + 5.0
        while not [e for e in seen if e.type == "goal_failed"] and time.monotonic() < deadline:
            time.sleep(0.05)
        failed = [e for e in seen if e.type == "goal_failed"]
        assert failed and failed[0].severity == Event.WARN and failed[0].source == "/sarathi/command_processor"
        assert (
            failed[0].error.val == ErrorCode.NOT_READY
            and failed[0].error.message == answer["result"].error_code.message
            and failed[0].error.hint
        )
        assert {kv.key: kv.value for kv in failed[0].data}["action"] == "/sarathi/move_to"
    finally:
        executor.shutdown(timeout_sec=1.0)
        caller.destroy_node()
        node.destroy_node()


FAULTY = """
from sarathi_core.estimator.interface import EstimatorPlugin
class Faulty(EstimatorPlugin):
    interface_version = 1
    def update(self, sample):
        raise RuntimeError("a bug in the plugin")
    def reset(self):
        raise RuntimeError("a bug in reset")
"""


def test_a_plugin_that_raises_costs_its_sample_and_the_estimator_goes_on(site, context, tmp_path, monkeypatch):
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger

    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    make_distribution(site, "faultypkg", GROUP, {"faulty": FAULTY})
    node = make(context, plugin="faulty")
    try:
        node.trigger_configure()
        node.trigger_activate()
        for k in range(3):
            node._on_joint_state(JointState(name=["a1"], position=[0.1 * k]))  # logged, not raised
        assert node._failed == 3
        answer = node._on_reset(Trigger.Request(), Trigger.Response())
        assert not answer.success and "RuntimeError: a bug in reset" in answer.message
        assert node.lifecycle_state[1] == "active"
    finally:
        node.destroy_node()
