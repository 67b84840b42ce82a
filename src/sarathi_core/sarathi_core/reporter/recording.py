"""Writing and reading rosbag2 bags of serialized messages. Pure Python, no ROS.

A bag is a directory, as ``ros2 bag record`` makes it: ``metadata.yaml`` (rosbag2
version 9) and one storage file, ``<name>.mcap`` (MCAP, the default) or
``<name>.db3`` (sqlite3). Every topic carries its type, its full message definition
(`definitions.MessageDefinitions`: ``ros2msg``, ``ros2idl`` for the types of services
and actions), its type hash and the QoS its publishers offered; messages are
CDR-serialized, stamped with the time they were received (ns since the epoch). Writing
and reading are done with the `rosbags` library; the bags describe themselves, so
`rosbags.highlevel.AnyReader` decodes them with no types of its own, and `ros2 bag
info/play`, the `mcap` CLI and Foxglove read the same files.

`Recording` writes one bag (thread-safe: subscription callbacks of several threads may
write); `Bag` reads one, messages in time order.
"""

from __future__ import annotations

import dataclasses
import datetime
import enum
import errno
import functools
import logging
import os
import pathlib
import queue
import threading
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any

import yaml

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.reporter.definitions import SEPARATOR, DefinitionError, MessageDefinitions, plain_idl

logger = logging.getLogger(__name__)

#: Key of the bag metadata's custom_data that holds when the recording began (ns since the epoch).
STARTED_KEY = "sarathi.started_ns"
#: Key of the custom_data that holds the GIDs (hex, comma-separated) of the framework's own service
#: clients seen while recording: whose calls are the framework's, not requests from outside.
FRAMEWORK_CLIENTS_KEY = "sarathi.framework_clients"
#: How often a sqlite3 bag commits what it has, s (an MCAP bag writes each 1 MiB chunk as it fills).
COMMIT_PERIOD_S = 1.0
#: What to do about a bag whose files are damaged (cut short, overwritten).
DAMAGED_HINT = (
    "its file is damaged or cut short; for MCAP, 'mcap recover FILE -o fixed.mcap' saves what is "
    "readable (then 'ros2 bag reindex'); otherwise record it again"
)


class RecordingError(SarathiError):
    """A bag that cannot be written or read."""

    default_code = ErrorCode.FAILURE


class BagFormat(enum.Enum):
    """Storage of a bag: rosbag2's two standard plugins."""

    MCAP = "mcap"
    SQLITE3 = "sqlite3"

    @classmethod
    def parse(cls, text: str | BagFormat) -> BagFormat:
        """``"mcap"`` or ``"sqlite3"`` -> the format.

        Raises:
            RecordingError: INVALID_PARAMETER for any other name.
        """
        if isinstance(text, cls):
            return text
        try:
            return cls(str(text).strip().lower())
        except ValueError:
            raise RecordingError(
                f"unknown bag format '{text}'",
                code=ErrorCode.INVALID_PARAMETER,
                hint=f"formats: {', '.join(f.value for f in cls)}",
            ) from None


@dataclasses.dataclass(frozen=True)
class QosSettings:
    """The QoS a publisher offered, as far as a bag keeps it.

    Attributes:
        reliable: RELIABLE (True) or BEST_EFFORT.
        transient_local: TRANSIENT_LOCAL (latched, True) or VOLATILE.
        depth: history depth (KEEP_LAST); 0 if unknown.
    """

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10


@dataclasses.dataclass(frozen=True)
class BagTopic:
    """One topic of a bag: name, type (``pkg/kind/Name``), message count and offered QoS."""

    name: str
    type_name: str
    message_count: int
    qos: tuple[QosSettings, ...] = ()
    definition: str = ""


def new_bag_path(
    parent: str | os.PathLike[str], now: datetime.datetime | None = None, prefix: str = ""
) -> pathlib.Path:
    """A fresh directory name for a bag under `parent`, named by the local time after `prefix`:
    ``2025-06-01_14-03-27`` (``_2``, ``_3``, ... appended if taken). The directory is not created."""
    stamp = prefix + (now or datetime.datetime.now()).strftime("%Y-%m-%d_%H-%M-%S")
    parent = pathlib.Path(parent)
    path, n = parent / stamp, 1
    while path.exists():
        n += 1
        path = parent / f"{stamp}_{n}"
    return path


def check_writable(directory: str | os.PathLike[str], create: bool = True) -> pathlib.Path:
    """Check that bags can be written into `directory`, creating it if needed (`create`; else it
    is enough that its nearest existing ancestor is a writable directory).

    Raises:
        RecordingError: INVALID_PARAMETER naming the directory and why it cannot be used.
    """
    path = pathlib.Path(directory).expanduser().absolute()
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    why = None
    if not existing.is_dir():
        why = f"{existing} is not a directory" if existing != path else "it is not a directory"
    elif not os.access(existing, os.W_OK | os.X_OK):
        why = f"{'it' if existing == path else existing} is not writable ({os.strerror(errno.EACCES).lower()})"
    elif create:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            why = f"it cannot be created ({exc.strerror or exc})"
    if why is not None:
        raise RecordingError(
            f"cannot record into {path}: {why}",
            code=ErrorCode.INVALID_PARAMETER,
            hint="choose a directory you can write to (the reporter's bag_dir parameter, or --out)",
        )
    return path


def _rosbags_qos(settings: QosSettings) -> Any:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    return Qos(
        QosHistory.KEEP_LAST if settings.depth else QosHistory.UNKNOWN,
        settings.depth,
        QosReliability.RELIABLE if settings.reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if settings.transient_local else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.AUTOMATIC,
        zero,
        False,
    )


def _settings(qos: Any) -> QosSettings:
    from rosbags.interfaces import QosDurability, QosReliability

    return QosSettings(
        reliable=qos.reliability != QosReliability.BEST_EFFORT,
        transient_local=qos.durability == QosDurability.TRANSIENT_LOCAL,
        depth=int(qos.depth),
    )


@dataclasses.dataclass(frozen=True)
class RecordingSummary:
    """What a closed recording holds: its directory, messages per topic, and span (s)."""

    path: pathlib.Path
    message_counts: Mapping[str, int]
    duration_s: float

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())

    def describe(self) -> str:
        topics = ", ".join(f"{t} {n}" for t, n in sorted(self.message_counts.items()))
        return (
            f"{self.path}: {self.message_count} messages in {self.duration_s:.1f} s on "
            f"{len(self.message_counts)} topics ({topics or 'none'})"
        )


class Recording:
    """One bag being written: topics are added as they are found, messages as they arrive.

    Thread-safe: any thread may add topics and write. The storage itself is written by a
    thread of the recording's own, in the order of the calls (sqlite3 objects belong to the
    thread that made them; and a subscription callback only queues its message).

    Args:
        path: the bag's directory; must not exist yet (its parent is created).
        bag_format: MCAP (default) or SQLITE3.
        definitions: where message definitions come from; default the installed interfaces.
        custom_data: strings stored in the bag's metadata (``custom_data``); `STARTED_KEY` is
            added: when the recording began, ns since the epoch.

    Raises:
        RecordingError: the directory exists or cannot be created (INVALID_PARAMETER).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        bag_format: BagFormat | str = BagFormat.MCAP,
        definitions: MessageDefinitions | None = None,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = pathlib.Path(path).expanduser()
        self.format = BagFormat.parse(bag_format)
        self._definitions = definitions or MessageDefinitions()
        check_writable(self.path.parent)
        if self.path.exists():
            raise RecordingError(
                f"cannot record into {self.path}: it exists already",
                code=ErrorCode.INVALID_PARAMETER,
                hint="a bag is always a new directory",
            )
        plugin = StoragePlugin.MCAP if self.format == BagFormat.MCAP else StoragePlugin.SQLITE3
        self._writer = Writer(self.path, version=Writer.VERSION_LATEST, storage_plugin=plugin)
        self.started_ns = time.time_ns()
        for key, value in {STARTED_KEY: str(self.started_ns), **(custom_data or {})}.items():
            self._writer.set_custom_data(str(key), str(value))
        self._lock = threading.Lock()
        self._connections: dict[str, Any] = {}
        self._counts: dict[str, int] = {}
        self._first_ns: int | None = None
        self._last_ns = 0
        self._last_commit = time.monotonic()
        self._summary: RecordingSummary | None = None
        self._failure: BaseException | None = None
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._serve, name=f"bag {self.path.name}", daemon=True)
        self._thread.start()
        try:
            self._call(self._writer.open)
        except Exception as exc:  # rosbags' WriterError, OSError
            self._queue.put(None)
            raise RecordingError(
                f"cannot record into {self.path}: {exc}",
                code=ErrorCode.INVALID_PARAMETER,
                hint="choose a directory you can write to",
            ) from exc

    # ------------------------------------------------------------ writer thread
    def _serve(self) -> None:
        """The storage's thread: run the queued calls in order until told to stop (None)."""
        while True:
            item = self._queue.get()
            if item is None:
                return
            function, args, reply = item
            try:
                result, error = function(*args), None
            except Exception as exc:  # handed to the caller, or kept for close()
                result, error = None, exc
            if reply is not None:
                reply.put((result, error))
            elif error is not None and self._failure is None:
                self._failure = error
                logger.error("writing %s failed: %s", self.path, error)

    def _call(self, function: Any, *args: Any) -> Any:
        """Run `function(*args)` on the storage's thread and wait for it."""
        reply: queue.SimpleQueue = queue.SimpleQueue()
        self._queue.put((function, args, reply))
        result, error = reply.get()
        if error is not None:
            raise error
        return result

    def _store(self, connection: Any, stamp_ns: int, data: bytes) -> None:
        self._writer.write(connection, stamp_ns, data)
        if self.format == BagFormat.SQLITE3 and time.monotonic() - self._last_commit > COMMIT_PERIOD_S:
            self._last_commit = time.monotonic()  # so that a crash loses at most a second of rows:
            connection_db = getattr(getattr(self._writer, "storage", None), "conn", None)
            if connection_db is not None:  # rosbags' sqlite3 storage otherwise commits on close
                connection_db.commit()

    # ------------------------------------------------------------------ writing
    @property
    def closed(self) -> bool:
        return self._summary is not None

    @property
    def topics(self) -> list[str]:
        with self._lock:
            return list(self._connections)

    @property
    def message_count(self) -> int:
        with self._lock:
            return sum(self._counts.values())

    def has_topic(self, topic: str) -> bool:
        with self._lock:
            return topic in self._connections

    def add_topic(self, topic: str, type_name: str, qos: Sequence[QosSettings] = ()) -> None:
        """Add a topic of type `type_name` (``pkg/kind/Name``) with its publishers' QoS.

        Raises:
            RecordingError: the recording is closed, or the topic is there already with another type.
            DefinitionError: the type's definition is not installed.
        """
        definition = self._definitions.definition(type_name)
        with self._lock:
            self._require_open()
            known = self._connections.get(topic)
            if known is not None:
                if known.msgtype != definition.type_name:
                    raise RecordingError(
                        f"{topic} is recorded as {known.msgtype}, not {type_name}", hint="one topic, one type"
                    )
                return
            self._connections[topic] = self._call(
                functools.partial(
                    self._writer.add_connection,
                    topic,
                    definition.type_name,
                    msgdef=definition.text,
                    rihs01=definition.rihs01,
                    offered_qos_profiles=[_rosbags_qos(q) for q in qos],
                )
            )
            self._counts[topic] = 0

    def write(self, topic: str, data: bytes | memoryview, stamp_ns: int) -> None:
        """Write one CDR-serialized message of an added topic, received at `stamp_ns` (ns since the epoch).

        Raises:
            RecordingError: the recording is closed or the topic was not added.
        """
        with self._lock:
            self._require_open()
            connection = self._connections.get(topic)
            if connection is None:
                raise RecordingError(f"{topic} is not a topic of this recording", hint="add_topic() it first")
            stamp_ns = int(stamp_ns)
            self._queue.put((self._store, (connection, stamp_ns, bytes(data)), None))
            self._counts[topic] += 1
            self._first_ns = stamp_ns if self._first_ns is None else min(self._first_ns, stamp_ns)
            self._last_ns = max(self._last_ns, stamp_ns)

    def set_custom_data(self, key: str, value: str) -> None:
        """Store `value` under `key` in the metadata's custom_data (written when the bag is closed)."""
        with self._lock:
            self._require_open()
            self._call(self._writer.set_custom_data, str(key), str(value))

    def close(self) -> RecordingSummary:
        """Finish the bag (index, summary, ``metadata.yaml``); idempotent. The summary of what it holds.

        Raises:
            RecordingError: writing the bag failed (the first failure; the bag is closed as far as it goes).
        """
        with self._lock:
            if self._summary is not None:
                return self._summary
            span = (self._last_ns - self._first_ns) * 1e-9 if self._first_ns is not None else 0.0
            self._summary = RecordingSummary(self.path, dict(self._counts), span)
            try:
                self._call(self._writer.close)
            finally:
                self._queue.put(None)
                self._thread.join(timeout=10.0)
            logger.info("recording closed: %s", self._summary.describe())
        if self._failure is not None:
            raise RecordingError(
                f"writing {self.path} failed: {self._failure}",
                hint="is the disk full? the bag holds what was written before",
            ) from self._failure
        return self._summary

    def _require_open(self) -> None:
        if self._summary is not None:
            raise RecordingError(f"the recording {self.path} is closed", hint="start a new one")

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Bag:
    """A rosbag2 bag (MCAP or sqlite3) opened for reading. Use as a context manager.

    Args:
        path: the bag's directory (with metadata.yaml), or its ``.mcap``/``.db3`` file.

    Raises:
        RecordingError: not a readable bag.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        from rosbags.rosbag2 import Reader

        path = pathlib.Path(path).expanduser()
        if path.is_file() and path.suffix in (".mcap", ".db3", ".yaml"):
            path = path.parent
        self.path = path
        if not (path / "metadata.yaml").is_file():
            hint = "give the bag's directory, the one with metadata.yaml"
            if path.is_dir() and (any(path.glob("*.mcap")) or any(path.glob("*.db3"))):
                hint = "the bag was not closed (no metadata.yaml); for MCAP, 'mcap recover' saves what was written"
            raise RecordingError(f"{path} is not a rosbag2 bag", code=ErrorCode.INVALID_REQUEST, hint=hint)
        try:
            info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
            self._format = BagFormat.parse(info["storage_identifier"])
            self.custom_data: dict[str, str] = dict(info.get("custom_data") or {})
            self._reader = Reader(path)
            self._reader.open()
        except Exception as exc:  # rosbags raises its own errors and OSError
            raise RecordingError(
                f"cannot read the bag {path}: {exc}",
                code=ErrorCode.INVALID_REQUEST,
                hint=f"is it a rosbag2 bag of version 8 or 9? If so, {DAMAGED_HINT}",
            ) from exc

    def close(self) -> None:
        self._reader.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def format(self) -> BagFormat:
        return self._format

    @property
    def framework_clients(self) -> frozenset[bytes]:
        """The GIDs of the framework's own service clients the recording saw (`FRAMEWORK_CLIENTS_KEY`)."""
        text = self.custom_data.get(FRAMEWORK_CLIENTS_KEY, "")
        return frozenset(bytes.fromhex(gid) for gid in text.split(",") if gid)

    @property
    def started_ns(self) -> int:
        """When the recording began (ns since the epoch): as recorded, else its first message."""
        try:
            return int(self.custom_data[STARTED_KEY])
        except (KeyError, ValueError):
            return self.start_ns

    @property
    def start_ns(self) -> int:
        return int(self._reader.start_time)

    @property
    def end_ns(self) -> int:
        return int(self._reader.end_time)

    @property
    def topics(self) -> dict[str, BagTopic]:
        found = {}
        for connection in self._reader.connections:
            # a rosbag2 reader's connections: their ext carries the offered QoS (a rosbag1 one's would not)
            qos = tuple(_settings(q) for q in getattr(connection.ext, "offered_qos_profiles", ()))
            found[connection.topic] = BagTopic(
                connection.topic, connection.msgtype, connection.msgcount, qos, connection.msgdef.data
            )
        return found

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """(topic, receive time in ns, CDR bytes) of every message (of `topics`), in time order."""
        wanted = None if topics is None else set(topics)
        connections = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        if not connections:
            return
        count = 0
        try:
            for connection, stamp_ns, data in self._reader.messages(connections=connections):
                yield connection.topic, int(stamp_ns), bytes(data)
                count += 1
        except Exception as exc:  # rosbags meets damaged data with any error (even OverflowError)
            raise RecordingError(
                f"the bag {self.path} is damaged: reading failed after {count} messages ({type(exc).__name__}: {exc})",
                code=ErrorCode.INVALID_REQUEST,
                hint=DAMAGED_HINT,
            ) from exc

    def typestore(self) -> Any:
        """A `rosbags` typestore of every type in the bag, built only from the definitions the bag holds."""
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.EMPTY)
        parsed: dict[str, Any] = {}
        for connection in self._reader.connections:
            store.register(rosbags_types(connection.msgdef.data, connection.msgtype, parsed))
        return store


def rosbags_types(definition: str, type_name: str, parsed: dict[str, Any] | None = None) -> dict[str, Any]:
    """The `rosbags` parse of a stored definition of `type_name`, ``ros2idl`` or ``ros2msg``.

    `parsed` keeps the types of each ``ros2idl`` part, for the next definition that has it (the
    parts recur from type to type, and rosbags' IDL parser is slow). Of a ``ros2msg`` text the type
    itself is put under its own name: rosbags files ``pkg/srv/Name`` as ``pkg/srv/msg/Name`` (bags
    of earlier Sarathi versions stored service types so)."""
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    if definition.startswith(f"{SEPARATOR}\nIDL: "):
        parsed = {} if parsed is None else parsed
        types: dict[str, Any] = {}
        for part in definition.split(f"{SEPARATOR}\n")[1:]:
            if part not in parsed:
                parsed[part] = get_types_from_idl(plain_idl(part.partition("\n")[2]))
            types.update(parsed[part])
        return types
    types = get_types_from_msg(definition, type_name)
    if type_name not in types:
        own = next(iter(types))  # the definition's first part is the type itself
        types = {type_name: types[own], **{k: v for k, v in types.items() if k != own}}
    return types


__all__ = [
    "STARTED_KEY",
    "Bag",
    "BagFormat",
    "BagTopic",
    "DefinitionError",
    "QosSettings",
    "Recording",
    "RecordingError",
    "RecordingSummary",
    "check_writable",
    "new_bag_path",
    "rosbags_types",
]
