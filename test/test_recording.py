"""Recording a run with the reporter, and replaying it: topics with their timing, requests against a
fresh system (thesis 6.1.2: reproduce a bug report from the requests that caused it)."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import ErrorCode
from sarathi_msgs.srv import GetPosition
from sarathi_sim.ports import free_udp_ports
from sarathi_system import cli, decode_bag
from test_robot import joint_goal, sim_config

pytestmark = pytest.mark.system

TARGET = [0.5, -1.2, 1.8, 0.3, 0.8, -0.4]
SEND_GOAL = "/sarathi/goto_position/_action/send_goal/_service_event"
GET_RESULT = "/sarathi/goto_position/_action/get_result/_service_event"


def recording_reporter(bag_dir) -> str:
    return f"""  reporter:
    parameters: {{record: true, bag_dir: {bag_dir}, bag_format: mcap, markers_rate_hz: 10.0, trail_s: 30.0}}
"""


def tolerant_sim_config(components: str = "", name: str = "recording-test") -> str:
    """test_robot's simulator system, the arm server and the robot tolerating long silences: this test
    shares the machine with others, and a lost link is not what it is about."""
    robot = ", velocity_scaling: 0.5, kuka_kr5_sdh.link_timeout_s: 0.5"
    return sim_config(*free_udp_ports(2), robot, components, name).replace(
        "max_late_cycles:=100", "max_late_cycles:=500"
    )


def stamps_s(messages) -> np.ndarray:
    return np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in messages])


def recording_for(client, seconds: float, timeout_s: float = 20.0) -> None:
    """Wait until the reporter's bag holds about `seconds` of /joint_states (250 Hz; the other
    topics add a little)."""
    from sarathi_msgs.srv import GetStatus

    deadline = time.monotonic() + timeout_s
    count = 0
    while time.monotonic() < deadline:
        answer = client.call(GetStatus, "/sarathi/reporter/get_status", GetStatus.Request())
        values = {kv.key: kv.value for kv in answer.components[0].values} if answer.components else {}
        count = int(values.get("recorded_messages", "0") or 0)
        if count >= 250 * seconds:
            return
        time.sleep(0.1)
    raise AssertionError(f"the reporter recorded {count} messages in {timeout_s:.0f} s")


def test_a_recorded_run_replays_its_topics_and_its_requests(system, client, tmp_path, env):
    bags = tmp_path / "bags"
    run = system(tolerant_sim_config(recording_reporter(bags)))
    assert "3/3 components active" in run.output, run.output
    markers = client.record(MarkerArray, "/sarathi/markers")
    seen = client.record(
        JointState, "/joint_states", qos=QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    )
    recording_for(client, 1.0)  # the reporter's and our subscriptions matched (a loaded machine: seconds)
    assert seen, "no /joint_states reach the test's own subscription"
    accepted, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(TARGET))
    assert accepted and response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message
    time.sleep(1.0)  # some rest at the target in the bag too
    run.stop()  # SIGTERM: the reporter closes the bag as it stops

    # ---- the bag: metadata, /joint_states at the arm server's 250 Hz, the goal and its result
    from sarathi_core.reporter.recording import Bag

    found = sorted(p for p in bags.iterdir() if p.is_dir())
    assert len(found) == 1 and (found[0] / "metadata.yaml").is_file(), list(bags.iterdir())
    with Bag(found[0]) as bag:
        topics = bag.topics
        assert {
            "/joint_states",
            "/robot_description",
            "/sarathi/report",
            "/sarathi/component_status",
            "/sarathi_sim/ground_truth",
            SEND_GOAL,
            GET_RESULT,
            "/sarathi/goto_position/_action/feedback",
            "/sarathi/goto_position/_action/status",
        } <= set(topics)
        received = np.array([s for _t, s, _d in bag.messages(["/joint_states"])]) * 1e-9
        states = [deserialize_message(d, JointState) for _t, _s, d in bag.messages(["/joint_states"])]
        results = [
            deserialize_message(d, GotoPosition.Impl.GetResultService.Event) for _t, _s, d in bag.messages([GET_RESULT])
        ]
    decoded = decode_bag(found[0])  # every message, by rosbags' AnyReader on its own
    assert set(decoded) == {t for t, info in topics.items() if info.message_count}
    goals = decoded[SEND_GOAL]
    sent = stamps_s(states)
    assert 0.0035 < np.median(np.diff(sent)) < 0.0045, "not the arm server's 4 ms"
    # nothing lost: what a subscriber of our own saw while the bag was being written, the bag holds
    ours = stamps_s([m for _t, m in seen])
    ours = ours[(ours >= sent[0]) & (ours <= sent[-1])]
    assert len(ours) > 250 and np.isin(np.round(ours, 6), np.round(sent, 6)).mean() > 0.995
    # stamped on receipt (bunched when the machine is busy), spanning what the robot sent: at least the
    # second at rest (the reporter's /joint_states may match after its other topics filled recording_for)
    assert received[-1] - received[0] > 1.0 and abs((received[-1] - received[0]) - (sent[-1] - sent[0])) < 0.5
    assert np.allclose(states[-1].position[:6], TARGET, atol=0.003)
    assert len(goals) == 1 and np.allclose(goals[0].request[0].goal.target.positions, TARGET)
    assert len(results) == 1 and results[0].response[0].status == 4  # SUCCEEDED
    assert results[0].response[0].result.error_code.val == ErrorCode.SUCCESS

    with open(next(found[0].glob("*.mcap")), "rb") as stream:  # an independent reader agrees
        from mcap.reader import make_reader

        counts = make_reader(stream).get_summary().statistics.channel_message_counts
        assert sum(counts.values()) == sum(t.message_count for t in topics.values())

    trails = [m for _t, array in markers for m in array.markers if m.ns == "tcp_trail"]
    assert trails and len(trails[-1].points) > 10, "no tcp trail on /sarathi/markers"
    end = trails[-1].points[-1]
    start = trails[0].points[0]
    assert np.hypot(end.x - start.x, end.y - start.y) > 0.05, "the trail did not follow the move"

    # ---- replay --topics /joint_states --rate 2: the same messages, twice as fast
    replayed = client.record(
        JointState, "/joint_states", qos=QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    )
    done = cli(
        "replay", str(found[0]), "--topics", "/joint_states", "--rate", "2", "--delay", "2.5", env=env, timeout=60
    )
    assert done.returncode == 0, done.stderr + done.stdout
    assert f"published {len(states)} messages" in done.stdout, done.stdout
    deadline = time.monotonic() + 5.0
    while len(replayed) < len(states) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert len(replayed) >= 0.98 * len(states), (len(replayed), len(states))
    got = np.array([t for t, _m in replayed])
    recorded_span, replay_span = received[-1] - received[0], got[-1] - got[0]
    assert 0.4 < replay_span / recorded_span < 0.7, (replay_span, recorded_span)  # about half as long
    assert np.allclose(stamps_s([m for _t, m in replayed])[:100], sent[:100])  # the recorded messages

    # ---- replay --requests against a fresh system: the goto is re-issued and the robot moves
    fresh = system(tolerant_sim_config(name="replay-test"))
    assert "2/2 components active" in fresh.output, fresh.output
    before = client.call(GetPosition, "/sarathi/get_position", GetPosition.Request())
    assert not np.allclose(before.joint_state.position[:6], TARGET, atol=0.05)
    done = cli("replay", str(found[0]), "--requests", env=env, timeout=90)
    assert done.returncode == 0, done.stderr + done.stdout
    assert "1. goal /sarathi/goto_position (GotoPosition)" in done.stdout, done.stdout
    assert done.stdout.count("SUCCEEDED: SUCCESS") == 2, done.stdout  # now, and as recorded
    after = client.call(GetPosition, "/sarathi/get_position", GetPosition.Request())
    assert np.allclose(after.joint_state.position[:6], TARGET, atol=0.003)


def test_record_and_replay_refuse_bad_input_clearly(tmp_path, env):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    done = cli("record", "--out", str(blocker / "bag"), "--duration", "0.1", env=env)
    assert done.returncode == 1 and "a_file: it is not a directory" in done.stderr, done.stderr
    done = cli("replay", str(tmp_path / "nothing"), env=env)
    assert done.returncode == 2 and "no bag" in done.stderr and "hint:" in done.stderr, done.stderr
    done = cli("replay", str(tmp_path), "--rate", "0", env=env)
    assert done.returncode == 2 and "--rate 0" in done.stderr, done.stderr
    assert (
        subprocess.run([sys.executable, "-m", "sarathi_core.cli", "replay"], capture_output=True, env=env).returncode
        == 2
    )
