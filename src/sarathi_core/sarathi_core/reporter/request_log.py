"""The requests a recording holds, in the order they were made, and when to make them again. Pure Python.

A recording holds requests as service events (`sarathi_core.ros.introspection`):
``<action>/_action/send_goal/_service_event`` (a goal arrived),
``<action>/_action/cancel_goal/_service_event`` (a cancel arrived),
``<action>/_action/get_result/_service_event`` (the goal ended: status and result) and
``<service>/_service_event`` (a call arrived, its response was sent). `collect` turns the
decoded events — rclpy messages or `rosbags` ones, they have the same fields — into
`RecordedRequest`s in the order the servers received them, each with its recorded answer.

Re-issuing them (``sarathi replay --requests``) keeps their order and spacing, and their
causality: a request made after an earlier goal had ended waits for that goal's result
(then keeps its original gap after it); one made while the goal was still running (a
cancel, a second goal to a busy component) goes at its original offset. `schedule`
works this out; `send_time` applies it as the replay runs.

Who made a request: a component's own goals (the command processor's ``plan_path`` and
``execute_path``, free motion's) carry ids of the framework's (`framework_goal_id`); a service
call carries its client's GID, and the recording holds the GIDs of the components' clients
(`recording.FRAMEWORK_CLIENTS_KEY`). `collect` marks those requests `internal`: a replay re-issues
only the others by default, since the framework makes its own again while it serves them.
"""

from __future__ import annotations

import dataclasses
import enum
import os
from collections.abc import Collection, Iterable, Mapping, Sequence
from typing import Any

from sarathi_core.framework.errors import ErrorCode

#: service_msgs/ServiceEventInfo event types
REQUEST_RECEIVED, RESPONSE_SENT = 1, 2
#: action_msgs/GoalStatus values
GOAL_STATUS = {0: "UNKNOWN", 1: "ACCEPTED", 2: "EXECUTING", 3: "CANCELING", 4: "SUCCEEDED", 5: "CANCELED", 6: "ABORTED"}

_ACTION_TOPICS = {
    "send_goal": "/_action/send_goal/_service_event",
    "cancel_goal": "/_action/cancel_goal/_service_event",
    "get_result": "/_action/get_result/_service_event",
}
_SERVICE_TOPIC = "/_service_event"

#: The first bytes of the id of a goal the framework sends itself. The id is an RFC 9562 version-8
#: UUID (the version for ids of an application's own layout): this mark, then random bits. A client's
#: goal ids (rclpy's) are random version-4 UUIDs, which never carry it.
FRAMEWORK_GOAL_MARK = b"SRTH"


def framework_goal_id() -> bytes:
    """A new goal id (16 bytes) that marks its goal as one the framework sent itself."""
    raw = bytearray(FRAMEWORK_GOAL_MARK + os.urandom(16 - len(FRAMEWORK_GOAL_MARK)))
    raw[6] = (raw[6] & 0x0F) | 0x80  # version 8
    raw[8] = (raw[8] & 0x3F) | 0x80  # the RFC 9562 variant
    return bytes(raw)


def is_framework_goal_id(goal_id: bytes) -> bool:
    """Whether `goal_id` (16 bytes) is one of `framework_goal_id`'s."""
    return len(goal_id) == 16 and goal_id.startswith(FRAMEWORK_GOAL_MARK) and goal_id[6] >> 4 == 8


class RequestKind(enum.Enum):
    GOAL = "goal"  # an action goal
    CANCEL = "cancel"  # a request to cancel a goal
    CALL = "call"  # a service call


@dataclasses.dataclass
class RecordedRequest:
    """One request as the recording holds it.

    Attributes:
        kind: goal, cancel or call.
        interface: the action's or service's name, e.g. ``/sarathi/goto_position``.
        interface_type: ``pkg/action/Name`` or ``pkg/srv/Name`` ("" for a cancel).
        stamp_ns: when the server received it, ns since the epoch.
        message: the goal (``Name_Goal``) or the request (``Name_Request``); None for a cancel.
        goal_id: the goal's UUID (16 bytes) for a goal or a cancel, else empty.
        answered_ns: when the goal ended / the response was sent, if recorded.
        answer: the result (``Name_Result``) or the response, if recorded.
        status: a goal's final status (action_msgs/GoalStatus), if recorded.
        client_gid: a call's client (16 bytes), else empty.
        internal: the framework made it itself while serving another request (a component's goal
            or call), not a client from outside.
    """

    kind: RequestKind
    interface: str
    interface_type: str
    stamp_ns: int
    message: Any = None
    goal_id: bytes = b""
    answered_ns: int | None = None
    answer: Any = None
    status: int | None = None
    client_gid: bytes = b""
    internal: bool = False


def request_topic(topic: str, type_name: str) -> tuple[str, str, str] | None:
    """(role, interface, interface type) of a request topic, None for any other topic.

    role: ``send_goal``, ``cancel_goal``, ``get_result`` or ``call``.
    """
    for role, suffix in _ACTION_TOPICS.items():
        if topic.endswith(suffix):
            interface = topic[: -len(suffix)]
            derived = {"send_goal": "_SendGoal_Event", "get_result": "_GetResult_Event"}.get(role)
            interface_type = type_name[: -len(derived)] if derived and type_name.endswith(derived) else ""
            return role, interface, interface_type
    if topic.endswith(_SERVICE_TOPIC) and type_name.endswith("_Event"):
        return "call", topic[: -len(_SERVICE_TOPIC)], type_name[: -len("_Event")]
    return None


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _uuid(goal_id: Any) -> bytes:
    return bytes(bytearray(int(v) for v in goal_id.uuid))


def collect(
    events: Iterable[tuple[str, str, Any]], since_ns: int = 0, framework_clients: Collection[bytes] = ()
) -> list[RecordedRequest]:
    """The requests in `events`, ordered by the time their servers received them.

    Args:
        events: (topic, type name, decoded event message) of the request topics of a recording;
            other topics are ignored.
        since_ns: requests received before this (ns since the epoch) are left out: the latched
            history a recording starts with holds requests made before it began.
        framework_clients: GIDs of the components' service clients: their calls are `internal`
            (goals are told by their ids).
    """
    framework_clients = frozenset(framework_clients)
    requests: list[RecordedRequest] = []
    goals: dict[tuple[str, bytes], RecordedRequest] = {}
    calls: dict[tuple[str, bytes, int], RecordedRequest] = {}
    results: list[tuple[str, str, Any]] = []
    seen: set[tuple] = set()
    for topic, type_name, event in events:
        found = request_topic(topic, type_name)
        if found is None:
            continue
        role, interface, interface_type = found
        info = event.info
        stamp = _stamp_ns(info.stamp)
        key = (
            topic,
            int(info.event_type),
            int(info.sequence_number),
            bytes(bytearray(int(v) for v in info.client_gid)),
            stamp,
        )
        if key in seen:  # the same event twice (a latched history read again)
            continue
        seen.add(key)
        if role == "get_result":
            if int(info.event_type) == RESPONSE_SENT and event.request and event.response:
                results.append((role, interface, event))
            continue
        if int(info.event_type) == RESPONSE_SENT and role == "call":
            results.append((role, interface, event))
            continue
        if int(info.event_type) != REQUEST_RECEIVED or not event.request or stamp < since_ns:
            continue
        request = event.request[0]
        if role == "send_goal":
            goal_id = _uuid(request.goal_id)
            recorded = RecordedRequest(
                RequestKind.GOAL,
                interface,
                interface_type,
                stamp,
                request.goal,
                goal_id,
                internal=is_framework_goal_id(goal_id),
            )
            goals[(interface, recorded.goal_id)] = recorded
        elif role == "cancel_goal":
            goal_id = _uuid(request.goal_info.goal_id)
            recorded = RecordedRequest(
                RequestKind.CANCEL, interface, "", stamp, None, goal_id, internal=is_framework_goal_id(goal_id)
            )
        else:
            recorded = RecordedRequest(
                RequestKind.CALL,
                interface,
                interface_type,
                stamp,
                request,
                client_gid=key[3],
                internal=key[3] in framework_clients,
            )
            calls[(interface, key[3], int(info.sequence_number))] = recorded
        requests.append(recorded)
    for role, interface, event in results:
        info = event.info
        if role == "get_result":
            goal = goals.get((interface, _uuid(event.request[0].goal_id)))
            if goal is not None:
                goal.answered_ns, goal.status = _stamp_ns(info.stamp), int(event.response[0].status)
                goal.answer = event.response[0].result
            continue
        gid = bytes(bytearray(int(v) for v in info.client_gid))
        call = calls.get((interface, gid, int(info.sequence_number)))
        if call is not None and event.response:
            call.answered_ns, call.answer = _stamp_ns(info.stamp), event.response[0]
    for request in requests:  # a cancel names the action of the goal it cancels
        if request.kind == RequestKind.CANCEL:
            goal = goals.get((request.interface, request.goal_id))
            request.interface_type = goal.interface_type if goal is not None else ""
    return sorted(requests, key=lambda r: r.stamp_ns)


@dataclasses.dataclass(frozen=True)
class Step:
    """When to re-issue one request.

    Attributes:
        index: the request's index in the list given to `schedule`.
        offset_s: its time after the first request, s, at the replay's rate.
        waits: (index of an earlier goal, gap_s): that goal had ended before this request was
            made, `gap_s` (at the replay's rate) earlier; wait for its result, then keep the gap.
    """

    index: int
    offset_s: float
    waits: tuple[tuple[int, float], ...] = ()


def schedule(requests: Sequence[RecordedRequest], rate: float = 1.0) -> list[Step]:
    """The steps of a replay of `requests` (ordered as `collect` returns them), at `rate` × speed.

    A goal whose end the recording does not hold (the recording stopped first) is never waited for.
    """
    if not requests:
        return []
    start = requests[0].stamp_ns
    steps, waited = [], set()
    for k, request in enumerate(requests):
        waits = []
        for j in range(k):
            earlier = requests[j]
            if (
                earlier.kind == RequestKind.GOAL
                and j not in waited
                and earlier.answered_ns is not None
                and earlier.answered_ns <= request.stamp_ns
            ):
                waits.append((j, (request.stamp_ns - earlier.answered_ns) * 1e-9 / rate))
                waited.add(j)
        steps.append(Step(k, (request.stamp_ns - start) * 1e-9 / rate, tuple(waits)))
    return steps


def send_time(step: Step, start_s: float, shift_s: float, finished_s: Mapping[int, float]) -> float:
    """When to send `step`'s request, on the replay's clock (s).

    Args:
        start_s: when the replay sent its first request.
        shift_s: how far the replay runs behind the recording so far (s, >= 0).
        finished_s: replay time at which each waited-for goal's result came.
    """
    at = start_s + step.offset_s + shift_s
    for j, gap_s in step.waits:
        at = max(at, finished_s[j] + gap_s)
    return at


def describe(message: Any, limit: int = 160) -> str:
    """A one-line account of an answer: its error code (name, message) and short scalar fields."""
    if message is None:
        return "-"
    parts = []
    fields = _fields(message)
    if "error_code" in fields:
        code = message.error_code
        try:
            name = ErrorCode(int(code.val)).name
        except ValueError:
            name = str(code.val)
        parts.append(name + (f" ({code.message})" if getattr(code, "message", "") else ""))
    for name in fields:
        if name == "error_code":
            continue
        value = getattr(message, name)
        if isinstance(value, bool) or isinstance(value, (int, float)):
            parts.append(f"{name}={value:.4g}" if isinstance(value, float) else f"{name}={value}")
        elif isinstance(value, str) and value and len(value) <= 60:
            parts.append(f"{name}={value!r}")
        elif isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
            parts.append(f"{name}=[{', '.join(value)}]")
    text = ", ".join(parts) or type(message).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fields(message: Any) -> list[str]:
    if hasattr(message, "get_fields_and_field_types"):  # rclpy
        return list(message.get_fields_and_field_types())
    if dataclasses.is_dataclass(message):  # rosbags
        return [f.name for f in dataclasses.fields(message)]
    return [name for name in vars(message) if not name.startswith("_")]


def outcome(request: RecordedRequest) -> str:
    """What the recorded request got: a goal's final status and result, a call's response."""
    if request.kind == RequestKind.CANCEL:
        return "-"
    if request.answered_ns is None:
        return "no answer recorded"
    text = describe(request.answer)
    if request.kind == RequestKind.GOAL:
        status = GOAL_STATUS[request.status] if request.status in GOAL_STATUS else str(request.status)
        text = f"{status}: {text}"
    return text
