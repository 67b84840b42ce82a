"""Recorded requests: collected from service events, ordered, matched with their answers, and
scheduled for a replay that keeps their order, spacing and causality (no ROS graph)."""

from __future__ import annotations

import numpy as np
import pytest
from action_msgs.srv import CancelGoal

from sarathi_core.reporter.request_log import (
    RequestKind,
    Step,
    collect,
    describe,
    framework_goal_id,
    is_framework_goal_id,
    outcome,
    request_topic,
    schedule,
    send_time,
)
from sarathi_msgs.action import GotoPosition, PlanPath
from sarathi_msgs.msg import ErrorCode as ErrorCodeMsg
from sarathi_msgs.srv import SetScene

S = 1_000_000_000
T0 = 1_700_000_000 * S
GOTO = "/sarathi/goto_position"
PLAN = "/sarathi/plan_path"


def _stamp(info, t_ns: int) -> None:
    info.stamp.sec, info.stamp.nanosec = divmod(t_ns, S)


def goal_event(action, uuid: int, t_ns: int, **goal):
    service = action.Impl.SendGoalService
    request = service.Request(goal=action.Goal(**goal))
    request.goal_id.uuid = np.full(16, uuid, dtype=np.uint8)
    event = service.Event(request=[request])
    event.info.event_type, event.info.sequence_number = 1, uuid
    _stamp(event.info, t_ns)
    return event


def result_event(action, uuid: int, t_ns: int, status: int = 4, code: int = 1):
    service = action.Impl.GetResultService
    request = service.Request()
    request.goal_id.uuid = np.full(16, uuid, dtype=np.uint8)
    result = action.Result()
    result.error_code.val = code
    event = service.Event(request=[request], response=[service.Response(status=status, result=result)])
    event.info.event_type = 2
    _stamp(event.info, t_ns)
    return event


def cancel_event(uuid: int, t_ns: int):
    request = CancelGoal.Request()
    request.goal_info.goal_id.uuid = np.full(16, uuid, dtype=np.uint8)
    event = CancelGoal.Event(request=[request])
    event.info.event_type = 1
    _stamp(event.info, t_ns)
    return event


def call_events(t_ns: int, answered_ns: int, sequence: int):
    """A set_scene call as rcl's introspection publishes it: REQUEST_RECEIVED, then RESPONSE_SENT."""
    received = SetScene.Event(request=[SetScene.Request(file_path="appendix_b.iv")])
    received.info.event_type, received.info.sequence_number = 1, sequence
    received.info.client_gid = np.full(16, 7, dtype=np.uint8)
    _stamp(received.info, t_ns)
    response = SetScene.Response(object_ids=["table", "cyl"], revision=3)
    response.error_code.val = 1
    sent = SetScene.Event(response=[response])
    sent.info.event_type, sent.info.sequence_number = 2, sequence
    sent.info.client_gid = np.full(16, 7, dtype=np.uint8)
    _stamp(sent.info, answered_ns)
    return received, sent


def topic(interface: str, role: str) -> str:
    return f"{interface}/_service_event" if role == "call" else f"{interface}/_action/{role}/_service_event"


SEND_GOTO = (topic(GOTO, "send_goal"), "sarathi_msgs/action/GotoPosition_SendGoal_Event")
RESULT_GOTO = (topic(GOTO, "get_result"), "sarathi_msgs/action/GotoPosition_GetResult_Event")
CANCEL_GOTO = (topic(GOTO, "cancel_goal"), "action_msgs/srv/CancelGoal_Event")
SEND_PLAN = (topic(PLAN, "send_goal"), "sarathi_msgs/action/PlanPath_SendGoal_Event")
RESULT_PLAN = (topic(PLAN, "get_result"), "sarathi_msgs/action/PlanPath_GetResult_Event")
SCENE = ("/sarathi/set_scene/_service_event", "sarathi_msgs/srv/SetScene_Event")


def recording():
    """A session: set_scene at 0 s; goto A 1-4 s; plan_path B at 5 s (after A ended) until 5.5 s;
    goto C at 6 s, cancelled at 6.5 s while it runs; C ends (cancelled) at 6.6 s."""
    scene_request, scene_response = call_events(T0, T0 + S // 10, sequence=1)
    return [  # in the order a bag may hold them (by receive time, not by the servers' stamps)
        (*SCENE, scene_request),
        (*SCENE, scene_response),
        (*SEND_GOTO, goal_event(GotoPosition, 1, T0 + 1 * S, timeout=30.0)),
        (*SEND_PLAN, goal_event(PlanPath, 2, T0 + 5 * S)),
        (*RESULT_GOTO, result_event(GotoPosition, 1, T0 + 4 * S)),
        (*RESULT_PLAN, result_event(PlanPath, 2, T0 + 5 * S + S // 2, status=6, code=-44)),
        (*SEND_GOTO, goal_event(GotoPosition, 3, T0 + 6 * S)),
        (*CANCEL_GOTO, cancel_event(3, T0 + 6 * S + S // 2)),
        (*RESULT_GOTO, result_event(GotoPosition, 3, T0 + 6 * S + 6 * S // 10, status=5, code=-26)),
        ("/joint_states", "sensor_msgs/msg/JointState", None),  # not a request: ignored
    ]


def test_requests_are_collected_in_order_with_their_answers():
    requests = collect(recording())
    assert [(r.kind, r.interface) for r in requests] == [
        (RequestKind.CALL, "/sarathi/set_scene"),
        (RequestKind.GOAL, GOTO),
        (RequestKind.GOAL, PLAN),
        (RequestKind.GOAL, GOTO),
        (RequestKind.CANCEL, GOTO),
    ]
    scene, a, b, c, cancel = requests
    assert scene.interface_type == "sarathi_msgs/srv/SetScene" and scene.message.file_path == "appendix_b.iv"
    assert scene.answered_ns == T0 + S // 10 and list(scene.answer.object_ids) == ["table", "cyl"]
    assert a.interface_type == "sarathi_msgs/action/GotoPosition" and a.message.timeout == 30.0
    assert a.goal_id == bytes([1] * 16) and a.answered_ns == T0 + 4 * S and a.status == 4
    assert b.status == 6 and b.answer.error_code.val == -44
    assert cancel.goal_id == c.goal_id and cancel.interface_type == "sarathi_msgs/action/GotoPosition"
    assert outcome(b) == "ABORTED: PATH_IN_COLLISION, planning_time=0, path_length=0"
    assert outcome(scene) == "SUCCESS, object_ids=[table, cyl], revision=3"
    assert outcome(cancel) == "-"

    later = collect(recording(), since_ns=T0 + 5 * S)  # the latched history before the start
    assert [r.interface for r in later] == [PLAN, GOTO, GOTO]
    assert collect(recording() + recording()) == requests  # an event read twice counts once


def test_a_replay_waits_for_the_goals_that_ended_before_and_not_for_those_still_running():
    steps = schedule(collect(recording()), rate=2.0)
    assert [s.offset_s for s in steps] == pytest.approx([0.0, 0.5, 2.5, 3.0, 3.25])
    assert steps[0].waits == () and steps[1].waits == ()
    assert steps[2].waits == ((1, pytest.approx(0.5)),)  # B came 1 s after A ended: 0.5 s at 2x
    assert steps[3].waits == ((2, pytest.approx(0.25)),)  # C came 0.5 s after B ended
    assert steps[4].waits == ()  # the cancel went while C ran: no wait

    # A takes 3 s longer in the replay: B follows A's result by its gap; the rest keeps B's spacing
    start = 100.0
    assert send_time(steps[1], start, 0.0, {}) == pytest.approx(100.5)
    at_b = send_time(steps[2], start, 0.0, {1: 105.0})
    assert at_b == pytest.approx(105.5)
    shift = at_b - start - steps[2].offset_s
    assert send_time(steps[4], start, shift, {}) == pytest.approx(at_b + 0.75)
    assert schedule([]) == []


def test_request_topics_are_recognised_by_name_and_type():
    assert request_topic(*SEND_GOTO) == ("send_goal", GOTO, "sarathi_msgs/action/GotoPosition")
    assert request_topic(*CANCEL_GOTO) == ("cancel_goal", GOTO, "")
    assert request_topic(*SCENE) == ("call", "/sarathi/set_scene", "sarathi_msgs/srv/SetScene")
    assert request_topic("/sarathi/goto_position/_action/feedback", "x/action/Y_FeedbackMessage") is None
    assert request_topic("/joint_states", "sensor_msgs/msg/JointState") is None


def test_answers_are_described_in_one_line():
    result = GotoPosition.Result(final_position_error=0.00012)
    result.error_code = ErrorCodeMsg(val=-4, message="a2 = 2.1 is beyond its limit 0.79")
    assert describe(result) == "JOINT_LIMITS_VIOLATED (a2 = 2.1 is beyond its limit 0.79), final_position_error=0.00012"
    assert describe(None) == "-"
    assert len(describe(result, limit=20)) == 20
    assert Step(0, 0.0).waits == ()


class _Bag:
    """Stands in for a recorded bag: its request topics, their messages (serialized), its start."""

    def __init__(self, events, started_ns: int) -> None:
        from rclpy.serialization import serialize_message

        from sarathi_core.reporter.recording import BagTopic

        self.path, self.started_ns, self.framework_clients = "/tmp/a-bag", started_ns, frozenset()
        self.topics = {t: BagTopic(t, type_name, 1) for t, type_name, _ in events}
        self._messages = [(t, 0, serialize_message(m)) for t, _, m in events]

    def messages(self, topics):
        return [m for m in self._messages if m[0] in topics]


def test_replaying_a_bag_whose_requests_all_predate_it_says_so():
    import argparse

    from sarathi_core.cli.bags import replay_requests
    from sarathi_core.reporter.recording import RecordingError

    scene_request, scene_response = call_events(T0, T0 + S // 10, sequence=1)
    events = [(*SCENE, scene_request), (*SCENE, scene_response)]
    with pytest.raises(RecordingError) as caught:  # recorded from the latched history only
        replay_requests(
            _Bag(events, started_ns=T0 + 5 * S), argparse.Namespace(topics=["/sarathi/set_scene"], rate=1.0)
        )
    assert (
        "no requests of /sarathi/set_scene made while it recorded: its 1 are from before it began"
        in caught.value.message
        and "start the recording, then" in caught.value.hint
    )
    with pytest.raises(RecordingError) as caught:  # none at all of what was asked for
        replay_requests(_Bag(events, started_ns=T0 - S), argparse.Namespace(topics=["/sarathi/move_to"], rate=1.0))
    assert caught.value.message.endswith("holds no requests of /sarathi/move_to") and "--topics" in caught.value.hint


def test_the_frameworks_own_goals_and_calls_are_marked_internal():
    """A move_to of a client; the command processor's plan_path under an id of the framework's, and a
    cancel of it; an event processor's call (its client's GID among the framework's); a client's call."""
    MOVE = "/sarathi/move_to"
    internal_id = framework_goal_id()
    planned = goal_event(PlanPath, 5, T0 + 1 * S)
    planned.request[0].goal_id.uuid = np.frombuffer(internal_id, dtype=np.uint8)
    cancelled = cancel_event(5, T0 + 2 * S)
    cancelled.request[0].goal_info.goal_id.uuid = np.frombuffer(internal_id, dtype=np.uint8)
    theirs, _ = call_events(T0 + 3 * S, T0 + 4 * S, 1)
    ours, _ = call_events(T0 + 5 * S, T0 + 6 * S, 2)
    ours.info.client_gid = np.full(16, 9, dtype=np.uint8)
    events = [
        (topic(MOVE, "send_goal"), "sarathi_msgs/action/MoveTo_SendGoal_Event", goal_event(GotoPosition, 1, T0)),
        (topic(PLAN, "send_goal"), "sarathi_msgs/action/PlanPath_SendGoal_Event", planned),
        (topic(PLAN, "cancel_goal"), "action_msgs/srv/CancelGoal_Event", cancelled),
        ("/sarathi/set_scene/_service_event", "sarathi_msgs/srv/SetScene_Event", theirs),
        ("/sarathi/set_scene/_service_event", "sarathi_msgs/srv/SetScene_Event", ours),
    ]
    requests = collect(events, framework_clients={bytes([9] * 16)})
    assert [(r.interface, r.kind, r.internal) for r in requests] == [
        (MOVE, RequestKind.GOAL, False),
        (PLAN, RequestKind.GOAL, True),
        (PLAN, RequestKind.CANCEL, True),
        ("/sarathi/set_scene", RequestKind.CALL, False),
        ("/sarathi/set_scene", RequestKind.CALL, True),
    ]
    assert requests[4].client_gid == bytes([9] * 16)
    assert [r.internal for r in collect(events)] == [False, True, True, False, False]  # no GIDs: calls external


def test_framework_goal_ids_are_version_8_uuids_that_client_ids_never_match():
    import uuid

    ids = [framework_goal_id() for _ in range(100)]
    assert len(set(ids)) == 100 and all(is_framework_goal_id(i) for i in ids)
    assert all(uuid.UUID(bytes=i).version == 8 and uuid.UUID(bytes=i).variant == uuid.RFC_4122 for i in ids)
    assert not any(is_framework_goal_id(uuid.uuid4().bytes) for _ in range(1000))
