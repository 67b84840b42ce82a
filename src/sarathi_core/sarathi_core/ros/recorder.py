"""Recording the topics of a running graph into a bag (the node side of `reporter.recording`).

`TopicRecorder` finds the wanted topics as they appear (`poll`, called from a timer),
subscribes to each with the QoS its publishers offer (as ``ros2 bag record`` does:
best effort if any publisher is, latched if every one is) and writes every message,
still serialized, into a `Recording`. The reporter and ``sarathi record`` both use it.

A service event names its caller only by the GID of the caller's client; the recorder also
notes the GIDs of the components' own clients of the recorded services (from the graph, at each
poll) and stores them in the bag (`recording.FRAMEWORK_CLIENTS_KEY`), so that a replay tells the
framework's own calls from the requests made from outside.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from sarathi_core.framework.errors import SarathiError
from sarathi_core.reporter.recording import (
    FRAMEWORK_CLIENTS_KEY,
    QosSettings,
    Recording,
    RecordingError,
    RecordingSummary,
)
from sarathi_core.ros.graph import is_component_node

#: What the reporter records by default (topics that are not published are skipped).
DEFAULT_TOPICS = (
    "/joint_states",
    "/sarathi/joint_estimate",
    "/sarathi/report",
    "/sarathi/events",
    "/sarathi/planned_path",
    "/sarathi/trajectory",
    "/sarathi/active_trajectory",
    "/sarathi/tracking",
    "/sarathi/component_status",
    "/robot_description",
    "/sarathi/scene_updates",
    "/sarathi_sim/ground_truth",
)
#: Queue of each recording subscription: a second and more of /joint_states at 250 Hz.
SUBSCRIPTION_DEPTH = 1000


def is_request_topic(topic: str, namespace: str = "/sarathi/") -> bool:
    """Whether `topic` carries requests or their progress: a service's or an action's events,
    an action's feedback or status, under `namespace`."""
    return topic.startswith(namespace) and (
        topic.endswith("/_service_event") or topic.endswith(("/_action/feedback", "/_action/status"))
    )


def client_endpoints(node: Any, service: str) -> list[tuple[str, str, bytes]]:
    """(node name, namespace, GID) of each endpoint of each client of `service` in the graph: its
    request writer and its reply reader (a service event's ``client_gid`` is one of them, which
    one depends on the RMW)."""
    found = []
    for lookup, topic in (
        (node.get_publishers_info_by_topic, f"rq{service}Request"),
        (node.get_subscriptions_info_by_topic, f"rr{service}Reply"),
    ):
        try:
            infos = lookup(topic, no_mangle=True)
        except Exception as exc:  # an RMW that names service topics otherwise: nothing found
            node.get_logger().debug(f"the clients of {service}: {exc}", throttle_duration_sec=60.0)
            continue
        found.extend((info.node_name, info.node_namespace, bytes(bytearray(info.endpoint_gid))[:16]) for info in infos)
    return found


def message_class(type_name: str) -> type:
    """The rclpy message class of ``pkg/kind/Name``, also of the types rosidl derives from
    services and actions (``pkg/action/Foo_SendGoal_Event``, ``pkg/srv/Bar_Request``, ...).

    Raises:
        SarathiError: INVALID_REQUEST if the type is not installed.
    """
    from sarathi_core.reporter.definitions import split_type_name

    pkg, kind, name = split_type_name(type_name)
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
    except ImportError as exc:
        raise SarathiError(
            f"the interfaces of {pkg} ({kind}) are not installed: {exc}", hint="source the workspace that builds them"
        ) from exc
    found = getattr(module, name, None)
    if inspect.isclass(found):
        return found
    for _attribute, cls in inspect.getmembers(module, inspect.isclass):  # derived types live beside theirs
        defining = importlib.import_module(cls.__module__)
        found = getattr(defining, name, None)
        if inspect.isclass(found):
            return found
    raise SarathiError(
        f"no type {type_name} is installed",
        hint=f"the {kind} types of {pkg}: " + ", ".join(n for n, _ in inspect.getmembers(module, inspect.isclass)),
    )


def offered_qos(node: Any, topic: str) -> list[QosSettings]:
    """The QoS of each publisher of `topic`, as the graph reports it."""
    return [
        QosSettings(
            reliable=info.qos_profile.reliability != ReliabilityPolicy.BEST_EFFORT,
            transient_local=info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
            depth=int(info.qos_profile.depth),
        )
        for info in node.get_publishers_info_by_topic(topic)
    ]


def subscription_qos(offered: Sequence[QosSettings]) -> QoSProfile:
    """A QoS that matches every offered one: reliable and latched only if all publishers are."""
    reliable = bool(offered) and all(q.reliable for q in offered)
    latched = bool(offered) and all(q.transient_local for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=SUBSCRIPTION_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class TopicRecorder:
    """Records the wanted topics of `node`'s graph into `recording` as they appear.

    Args:
        node: the rclpy node whose subscriptions receive the messages.
        recording: the open bag.
        topics: topic names to record (those not published are skipped until they are).
        requests: also record every request topic under /sarathi (`is_request_topic`).
        on_problem: called with a message when a topic cannot be recorded (once per topic).
    """

    def __init__(
        self,
        node: Any,
        recording: Recording,
        topics: Iterable[str],
        requests: bool = True,
        on_problem: Callable[[str], None] | None = None,
    ) -> None:
        self._node = node
        self.recording = recording
        self._topics = set(topics)
        self._requests = requests
        self._on_problem = on_problem or (lambda text: node.get_logger().warning(text))
        self._subscriptions: dict[str, Any] = {}
        self._refused: set[str] = set()
        self._group = MutuallyExclusiveCallbackGroup()
        self.framework_clients: set[bytes] = set()  # GIDs of the components' clients of recorded services

    def wanted(self, topic: str) -> bool:
        return topic in self._topics or (self._requests and is_request_topic(topic))

    def poll(self) -> list[str]:
        """Subscribe to the wanted topics that have appeared since the last poll; the new ones."""
        if self.recording.closed:
            return []
        added = []
        for topic, types in self._node.get_topic_names_and_types():
            if topic in self._subscriptions or topic in self._refused or not self.wanted(topic):
                continue
            if len(types) != 1:
                self._refuse(topic, f"{topic} has publishers of several types ({', '.join(types)}); not recorded")
                continue
            offered = offered_qos(self._node, topic)
            if not offered:
                continue  # a subscriber only: wait for a publisher
            try:
                cls = message_class(types[0])
                self.recording.add_topic(topic, types[0], offered)
            except SarathiError as exc:
                self._refuse(topic, f"{topic} is not recorded: {exc}")
                continue
            self._subscriptions[topic] = self._node.create_subscription(
                cls, topic, self._writer(topic), subscription_qos(offered), raw=True, callback_group=self._group
            )
            self._node.get_logger().debug(f"recording {topic} ({types[0]})")  # the caller tells of `added`
            added.append(topic)
        self._note_framework_clients()
        return added

    def _note_framework_clients(self) -> None:
        """Add the GIDs of the components' clients of every recorded service to `framework_clients`."""
        for topic in self._subscriptions:
            if topic.endswith("/_service_event") and "/_action/" not in topic:
                self.framework_clients.update(
                    gid
                    for name, namespace, gid in client_endpoints(self._node, topic[: -len("/_service_event")])
                    if is_component_node(name, namespace)
                )

    def _refuse(self, topic: str, text: str) -> None:
        self._refused.add(topic)
        self._on_problem(text)

    def _writer(self, topic: str) -> Callable[[bytes, Any], None]:
        clock, recording = self._node.get_clock(), self.recording

        def write(data: bytes, info: Any) -> None:  # two parameters: rclpy passes the message info
            """Write one message, stamped with the time DDS received it (not when Python got to it)."""
            stamp_ns = (info or {}).get("received_timestamp") or clock.now().nanoseconds
            try:
                recording.write(topic, data, stamp_ns)
            except RecordingError:
                if not recording.closed:  # closed meanwhile: the message came too late
                    raise

        return write

    def _drain(self, topic: str, subscription: Any) -> int:
        """Write the messages still queued for `subscription` (a busy process lags behind a
        250 Hz topic); how many. Uses rclpy's take, as its executor does."""
        write, taken = self._writer(topic), 0
        try:
            with subscription.handle:
                while taken < SUBSCRIPTION_DEPTH:
                    message = subscription.handle.take_message(subscription.msg_type, True)
                    if message is None:
                        break
                    write(*message)
                    taken += 1
        except Exception as exc:  # a destroyed handle or context: nothing more to take
            self._node.get_logger().debug(f"draining {topic}: {exc}")
        return taken

    @property
    def recorded_topics(self) -> list[str]:
        return sorted(self._subscriptions)

    def close(self) -> RecordingSummary:
        """Stop the subscriptions and finish the bag (idempotent)."""
        for topic, subscription in list(self._subscriptions.items()):
            self._drain(topic, subscription)
        try:
            if not self.recording.closed:
                try:
                    self._note_framework_clients()
                except Exception as exc:  # a context shutting down: the clients noted so far
                    self._node.get_logger().debug(f"the framework's clients: {exc}")
                self.recording.set_custom_data(
                    FRAMEWORK_CLIENTS_KEY, ",".join(sorted(gid.hex() for gid in self.framework_clients))
                )
            return self.recording.close()  # before destroying: the process may be stopping under us
        finally:
            subscriptions, self._subscriptions = self._subscriptions, {}
            for subscription in subscriptions.values():
                try:
                    self._node.destroy_subscription(subscription)
                except Exception as exc:  # a context already shut down: the handles go with it
                    self._node.get_logger().debug(f"destroying a recording subscription: {exc}")
