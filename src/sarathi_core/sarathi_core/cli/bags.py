"""``sarathi record`` and ``sarathi replay``: rosbag2 bags of a running system, and playing them back.

``record`` records on its own, from the command line, until Ctrl-C (or ``--duration``):
the same topics and requests as the reporter's recording (`ros.recorder`), into a bag of
its own; it needs no reporter. ``replay BAG`` publishes the recorded topics again with
their timing (``--rate``, ``--loop``, ``--topics``); ``replay BAG --requests`` re-issues the
recorded requests — action goals, cancels, service calls — against a live system, in
order and with their spacing (`reporter.request_log`), waits for each goal's result and
prints what each request returned next to what it returned when it was recorded. It
re-issues only the requests made from outside the framework: the framework's own (the
command processor's plan_path and execute_path goals of a move_to, ...) it makes again while
serving them; ``--all-requests`` re-issues those too.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import signal
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.reporter import request_log
from sarathi_core.reporter.recording import DAMAGED_HINT, Bag, BagFormat, Recording, RecordingError, new_bag_path

#: Queue of each replay publisher: with reliable QoS a subscriber may lag this far behind without
#: losing a message (4 s of /joint_states at 250 Hz).
PUBLISH_DEPTH = 1000
#: Longest wait for discovery to find a server the recording used, s.
SERVER_WAIT_S = 10.0


def default_bag_dir() -> pathlib.Path:
    from sarathi_core.framework.settings import state_dir

    return state_dir() / "bags"


def bag_path_for(out: str | None) -> pathlib.Path:
    """Where ``record`` writes: ``--out`` itself if it does not exist yet, a new bag named by the
    time inside it if it is a directory, else a new bag under ``$SARATHI_STATE_DIR/bags``."""
    if out is None:
        return new_bag_path(default_bag_dir())
    path = pathlib.Path(out).expanduser()
    return new_bag_path(path) if path.is_dir() else path


def find_bag(name: str) -> pathlib.Path:
    """A bag's directory from its path, or from its name under ``$SARATHI_STATE_DIR/bags``
    (``latest``: the newest there or in a demo's run folder, ``$SARATHI_STATE_DIR/runs/*/``).

    Raises:
        RecordingError: INVALID_REQUEST if there is no such bag.
    """
    from sarathi_core.framework.settings import state_dir

    path = pathlib.Path(name).expanduser()
    if path.exists():
        return path
    bags = default_bag_dir()
    if name == "latest":
        candidates = [*bags.glob("*/metadata.yaml"), *(state_dir() / "runs").glob("*/*/metadata.yaml")]
        if candidates:
            return max(candidates, key=lambda p: p.stat().st_mtime).parent
    elif (bags / name).exists():
        return bags / name
    raise RecordingError(
        f"no bag '{name}'" + (" (nothing recorded yet)" if name == "latest" else ""),
        code=ErrorCode.INVALID_REQUEST,
        hint=f"give a bag's directory, or the name of one under {bags} (or 'latest'); "
        "./sarathi record or ./sarathi demo records one",
    )


def _stop_on_signals() -> threading.Event:
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return stop


# ------------------------------------------------------------------------ record
def record(args: argparse.Namespace, out: Callable[[str], None] = print) -> int:
    """Record until Ctrl-C / SIGTERM (or ``--duration``); the summary is printed."""
    from sarathi_core.ros.graph import GraphClient
    from sarathi_core.ros.recorder import DEFAULT_TOPICS, TopicRecorder

    stop = _stop_on_signals()
    path = bag_path_for(args.out)
    recording = Recording(path, BagFormat.parse(args.format), custom_data={"recorder": "sarathi record"})
    with GraphClient("sarathi_cli_record") as graph:
        recorder = TopicRecorder(
            graph.node,
            recording,
            args.topics or DEFAULT_TOPICS,
            requests=not args.no_requests,
            on_problem=lambda text: out(f"  ! {text}"),
        )
        out(f"recording into {path} ({recording.format.value}); Ctrl-C stops")
        deadline = time.monotonic() + args.duration if args.duration else None
        try:
            while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
                for topic in recorder.poll():
                    out(f"  + {topic}")
                stop.wait(0.5 if deadline is None else max(0.0, min(0.5, deadline - time.monotonic())))
        finally:
            summary = recorder.close()
    out(f"recorded {summary.describe()}")
    return 0


# ------------------------------------------------------------------------ replay
def replay(args: argparse.Namespace, out: Callable[[str], None] = print) -> int:
    if not (args.rate > 0):
        raise SarathiError(
            f"--rate {args.rate} is not positive",
            code=ErrorCode.INVALID_REQUEST,
            hint="1 plays at the recorded speed, 2 twice as fast, 0.5 at half speed",
        )
    with Bag(find_bag(args.bag)) as bag:
        if args.requests:
            return replay_requests(bag, args, out)
        return replay_topics(bag, args, out)


def _publisher_qos(topic: Any) -> Any:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    offered = topic.qos
    reliable = not offered or all(q.reliable for q in offered)
    latched = bool(offered) and all(q.transient_local for q in offered)
    return QoSProfile(
        depth=max([PUBLISH_DEPTH, *(q.depth for q in offered)]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def replay_topics(bag: Bag, args: argparse.Namespace, out: Callable[[str], None] = print) -> int:
    """Publish the bag's topics with their recorded timing, `args.rate` times as fast."""
    from sarathi_core.ros.graph import GraphClient
    from sarathi_core.ros.recorder import is_request_topic, message_class

    topics = bag.topics
    if args.topics:
        unknown = [t for t in args.topics if t not in topics]
        if unknown:
            raise RecordingError(
                f"the bag has no topic {', '.join(unknown)}",
                code=ErrorCode.INVALID_REQUEST,
                hint=f"its topics: {', '.join(sorted(topics))}",
            )
        chosen = list(args.topics)
    else:  # requests are re-issued with --requests, not published as topics
        chosen = [t for t in topics if not is_request_topic(t, "/")]
    chosen = [t for t in chosen if topics[t].message_count]
    if not chosen:
        raise RecordingError(
            f"{bag.path} holds no messages to publish",
            code=ErrorCode.INVALID_REQUEST,
            hint="choose topics with --topics",
        )
    stop = _stop_on_signals()
    with GraphClient("sarathi_cli_replay") as graph:
        publishers = {
            t: graph.node.create_publisher(message_class(topics[t].type_name), t, _publisher_qos(topics[t]))
            for t in chosen
        }
        plural = "s" if len(chosen) != 1 else ""
        out(
            f"replaying {sum(topics[t].message_count for t in chosen)} messages on {len(chosen)} topic{plural} "
            f"of {bag.path} at {args.rate:g}x{' in a loop' if args.loop else ''}"
        )
        stop.wait(args.delay)  # let subscribers discover the new publishers
        passes, published = 0, 0
        began = time.monotonic()
        while not stop.is_set():
            published += _play_once(bag, chosen, publishers, args.rate, stop)
            passes += 1
            if not args.loop:
                break
        elapsed = time.monotonic() - began
    out(f"published {published} messages in {elapsed:.2f} s ({passes} pass{'es' if passes != 1 else ''})")
    return 0


def _play_once(bag: Bag, topics: Sequence[str], publishers: dict, rate: float, stop: threading.Event) -> int:
    first_ns, start, count = None, time.monotonic(), 0
    for topic, stamp_ns, data in bag.messages(topics):
        if first_ns is None:
            first_ns = stamp_ns
        delay = start + (stamp_ns - first_ns) * 1e-9 / rate - time.monotonic()
        if delay > 0 and stop.wait(delay):
            break
        if stop.is_set():
            break
        publishers[topic].publish(data)
        count += 1
    return count


class _Replayed:
    """One re-issued goal: its handle and, once it ended, when and with what."""

    def __init__(self) -> None:
        self.handle: Any = None
        self.sent_s = 0.0
        self.finished_s: float | None = None
        self.status: int | None = None
        self.result: Any = None
        self.error = ""
        self.done = threading.Event()


def replay_requests(bag: Bag, args: argparse.Namespace, out: Callable[[str], None] = print) -> int:
    """Re-issue the bag's requests against the live system; print what each returned."""
    from rclpy.serialization import deserialize_message

    from sarathi_core.ros.actions import ActionClient
    from sarathi_core.ros.graph import GraphClient
    from sarathi_core.ros.recorder import message_class

    topics = bag.topics
    interfaces = {
        t: found[1] for t, info in topics.items() if (found := request_log.request_topic(t, info.type_name)) is not None
    }
    request_topics = [t for t, interface in interfaces.items() if not args.topics or interface in args.topics]

    def decoded(topic: str, stamp_ns: int, data: bytes) -> Any:
        try:
            return deserialize_message(data, message_class(topics[topic].type_name))
        except Exception as exc:  # rclpy raises its RMWError on bytes that are not the type's CDR
            raise RecordingError(
                f"the bag {bag.path} is damaged: a message of {topic} (received at {stamp_ns} ns) is not a "
                f"{topics[topic].type_name}: {exc}",
                code=ErrorCode.INVALID_REQUEST,
                hint=f"nothing was re-issued; leave {interfaces[topic]} out (--topics the others), or: {DAMAGED_HINT}",
            ) from exc

    def events():
        return ((t, topics[t].type_name, decoded(t, stamp, data)) for t, stamp, data in bag.messages(request_topics))

    recorded = request_log.collect(events(), since_ns=bag.started_ns, framework_clients=bag.framework_clients)
    requests = recorded if getattr(args, "all_requests", False) else [r for r in recorded if not r.internal]
    if len(requests) < len(recorded):
        out(
            f"leaving out the framework's own {len(recorded) - len(requests)} requests (--all-requests "
            "re-issues them too)"
        )
    if recorded and not requests:
        raise RecordingError(
            f"{bag.path} holds only the framework's own requests ({len(recorded)})",
            code=ErrorCode.INVALID_REQUEST,
            hint="--all-requests re-issues them; the framework makes them itself while serving a request from outside",
        )
    if not requests:
        which = f" of {', '.join(args.topics)}" if args.topics else ""
        earlier = len(request_log.collect(events()))
        if earlier:
            raise RecordingError(
                f"{bag.path} holds no requests{which} made while it recorded: its {earlier} "
                "are from before it began (the latched history a recording starts with)",
                code=ErrorCode.INVALID_REQUEST,
                hint="start the recording, then make the requests to re-issue later",
            )
        raise RecordingError(
            f"{bag.path} holds no requests{which}",
            code=ErrorCode.INVALID_REQUEST,
            hint="requests are recorded with the reporter's record_requests (default true) "
            "or by 'sarathi record'"
            + ("; --topics names the services and actions (e.g. /sarathi/move_to)" if args.topics else ""),
        )
    steps = request_log.schedule(requests, args.rate)
    stop = _stop_on_signals()
    failures = 0
    with GraphClient("sarathi_cli_replay") as graph:
        actions: dict[str, Any] = {}
        services: dict[str, Any] = {}
        replayed: dict[int, _Replayed] = {}
        by_goal_id: dict[tuple[str, bytes], int] = {}
        reported: set[int] = set()

        def client_for(request: request_log.RecordedRequest) -> Any:
            table = actions if request.kind != request_log.RequestKind.CALL else services
            if request.interface not in table:
                cls = message_class(request.interface_type)
                client = (
                    ActionClient(graph.node, cls, request.interface)
                    if table is actions
                    else graph.node.create_client(cls, request.interface)
                )
                patience = min(args.timeout, SERVER_WAIT_S)
                ready = (
                    client.wait_for_server(timeout_sec=patience)
                    if table is actions
                    else client.wait_for_service(timeout_sec=patience)
                )
                if not ready:
                    raise SarathiError(
                        f"{request.interface} is not available",
                        code=ErrorCode.NOT_READY,
                        hint="start the system first ('./sarathi up'), with the components the recording used",
                    )
                time.sleep(0.3)  # let the server discover this client too (a first answer can be lost)
                table[request.interface] = client
            return table[request.interface]

        def report_finished() -> None:
            for index, goal in replayed.items():
                if index in reported or not goal.done.is_set():
                    continue
                reported.add(index)
                request = requests[index]
                took = goal.finished_s - goal.sent_s
                got = goal.error or (
                    f"{request_log.GOAL_STATUS.get(goal.status, goal.status)}: {request_log.describe(goal.result)}"
                )
                out(
                    f"[{goal.finished_s - began:8.2f} s]   result of goal {index + 1} ({request.interface}) "
                    f"after {took:.2f} s: {got}"
                )
                out(f"{'':14}recorded: {request_log.outcome(request)}{_recorded_duration(request)}")

        def wait(until_s: float, goals: Sequence[int] = ()) -> None:
            """Until `until_s` (replay clock) and the given goals have ended, reporting results meanwhile."""
            deadline = time.monotonic() + args.timeout
            while not stop.is_set():
                report_finished()
                pending = [j for j in goals if not replayed[j].done.is_set()]
                now = time.monotonic()
                if not pending and now >= until_s:
                    return
                if pending and now > deadline:
                    for j in pending:
                        replayed[j].error = f"no result within {args.timeout:g} s"
                        replayed[j].finished_s = now
                        replayed[j].done.set()
                    continue
                stop.wait(min(0.02, max(0.0, until_s - now)) if not pending else 0.02)

        missing: dict[str, str] = {}  # interface -> why it cannot be reached
        for request in requests:  # find every server first, so that the spacing holds
            if request.kind != request_log.RequestKind.CANCEL and request.interface not in missing:
                try:
                    client_for(request)
                except SarathiError as exc:
                    missing[request.interface] = str(exc)
                    out(f"! {exc}")
        out(f"re-issuing {len(requests)} requests of {bag.path} at {args.rate:g}x")
        began, shift = time.monotonic(), 0.0
        for step in steps:
            request = requests[step.index]
            waited = [j for j, _gap in step.waits if j in replayed]
            wait(0.0, waited)
            finished = {j: replayed[j].finished_s for j in waited}
            sendable = dataclasses.replace(step, waits=tuple(w for w in step.waits if w[0] in finished))
            at = request_log.send_time(sendable, began, shift, finished)
            wait(at)
            if stop.is_set():
                break
            now = time.monotonic()
            shift = max(shift, now - began - step.offset_s)
            number = f"{step.index + 1}"
            if request.interface in missing:
                out(
                    f"[{now - began:8.2f} s] {number}. {request.kind.value} {request.interface}: not sent, "
                    "the server is not available"
                )
                failures += 1
                continue
            client = client_for(request) if request.kind != request_log.RequestKind.CANCEL else None
            if request.kind == request_log.RequestKind.GOAL:
                goal = replayed[step.index] = _Replayed()
                goal.sent_s = time.monotonic()
                by_goal_id[(request.interface, request.goal_id)] = step.index
                out(
                    f"[{goal.sent_s - began:8.2f} s] {number}. goal {request.interface} "
                    f"({request.interface_type.rsplit('/', 1)[-1]})"
                )
                _send_goal(client, request.message, goal)
            elif request.kind == request_log.RequestKind.CANCEL:
                index = by_goal_id.get((request.interface, request.goal_id))
                target = replayed.get(index) if index is not None else None
                if target is None or target.handle is None:
                    out(
                        f"[{now - began:8.2f} s] {number}. cancel on {request.interface}: its goal was not "
                        "re-issued (or not accepted yet); skipped"
                    )
                    continue
                target.handle.cancel_goal_async()
                out(f"[{now - began:8.2f} s] {number}. cancel goal {index + 1} ({request.interface})")
            else:
                out(
                    f"[{now - began:8.2f} s] {number}. call {request.interface} "
                    f"({request.interface_type.rsplit('/', 1)[-1]})"
                )
                response = _call(client, request.message, args.timeout)
                got = request_log.describe(response) if response is not None else f"no answer within {args.timeout:g} s"
                failures += response is None
                out(f"{'':14}returned: {got}")
                out(f"{'':14}recorded: {request_log.outcome(request)}")
        wait(0.0, [j for j in replayed])  # the goals still running
        report_finished()
        failures += sum(1 for g in replayed.values() if g.error)
    if stop.is_set():
        out("stopped")
    if failures:
        raise SarathiError(
            f"{failures} of {len(requests)} requests got no answer",
            code=ErrorCode.TIMEOUT,
            hint="is every component the recording used up? see the lines above",
        )
    out(f"re-issued {len(requests)} requests")
    return 0


def _recorded_duration(request: request_log.RecordedRequest) -> str:
    if request.answered_ns is None:
        return ""
    return f" after {(request.answered_ns - request.stamp_ns) * 1e-9:.2f} s"


def _send_goal(client: Any, goal_msg: Any, goal: _Replayed) -> None:
    def accepted(future: Any) -> None:
        try:
            goal.handle = future.result()
        except Exception as exc:  # the server went away
            goal.error, goal.finished_s = f"goal not sent: {exc}", time.monotonic()
            goal.done.set()
            return
        if not goal.handle.accepted:
            goal.error, goal.finished_s = "goal rejected", time.monotonic()
            goal.done.set()
            return
        goal.handle.get_result_async().add_done_callback(finished)

    def finished(future: Any) -> None:
        try:
            response = future.result()
            goal.status, goal.result = int(response.status), response.result
        except Exception as exc:
            goal.error = f"no result: {exc}"
        goal.finished_s = time.monotonic()
        goal.done.set()

    client.send_goal_async(goal_msg).add_done_callback(accepted)


def _call(client: Any, request: Any, timeout_s: float) -> Any | None:
    from sarathi_core.ros.actions import answer_of

    return answer_of(client, request, timeout_s)
