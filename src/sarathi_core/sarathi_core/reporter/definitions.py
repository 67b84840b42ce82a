"""Message definitions of ROS 2 interface types, as rosbag2 keeps them in a bag. Pure Python, no ROS.

rosbag2 stores, with every topic, the full definition of its type, so that a reader needs
nothing else to decode the messages; next to it goes the type's RIHS01 hash (REP 2011).
There are two encodings, and a type gets the one its interface files are written in:

- ``ros2msg``, for message types (``pkg/msg/Name``): the type's own ``.msg`` text, then
  every type it uses (transitively), each after a line of 80 ``=`` and ``MSG: pkg/Name``.
  Not for one that uses ``char`` (say ``service_msgs/ServiceEventInfo``): rosidl takes it
  for uint8 (in its IDL, and so in the hash), ``rosbags`` for a type of its own, and would
  refuse the bag's hash; such a type is stored as IDL, as rosidl wrote it.
- ``ros2idl``, for the types of services and actions (``pkg/srv/Name_Request``,
  ``pkg/action/Name_Goal``, ...), which have no ``.msg`` file (and which a ``ros2msg``
  reader such as ``rosbags`` would file under ``pkg/msg/``): each part after a line of 80
  ``=`` and ``IDL: pkg/kind/Name``, the first the type itself. A part is an ``.idl`` file
  rosidl installs (its ``#include`` lines and comment annotations left out, `plain_idl`),
  or, for the types rosidl derives from a service or an action and writes no file for
  (``Foo_Event``, ``Bar_SendGoal_Request``, ``Bar_FeedbackMessage``, ...), their structs
  with rosidl's fixed wrapper fields.

The texts come from the installed interface files under the prefixes of
``AMENT_PREFIX_PATH`` (``share/<pkg>/msg/*.msg``, ``share/<pkg>/<kind>/*.idl``), as
rosbag2's local definition source reads them, and the hashes from the ``.json`` type
descriptions rosidl installs beside them. ``rosbags.highlevel.AnyReader`` checks each
hash against the definition it parses: the two agree.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import re
import threading
from collections.abc import Callable, Sequence

from sarathi_core.framework.errors import ErrorCode, SarathiError

#: The separator rosbag2 puts before each used type's definition.
SEPARATOR = "=" * 80
#: The encodings of a definition (a bag's ``encoding`` of a type's definition).
MSG_ENCODING = "ros2msg"
IDL_ENCODING = "ros2idl"

PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    }
)

_UUID = "unique_identifier_msgs/msg/UUID"
_TIME = "builtin_interfaces/msg/Time"
_EVENT_INFO = "service_msgs/msg/ServiceEventInfo"
#: A ``char`` field (or constant) in a ``.msg`` text: uint8 to rosidl, a type of its own to rosbags
_CHAR_FIELD = re.compile(r"^[ \t]*char\b", re.MULTILINE)
#: ``#include "pkg/kind/Name.idl"`` lines of an .idl file (the included type's resource name)
_INCLUDE = re.compile(r'^[ \t]*#include[ \t]+["<]([A-Za-z0-9_/]+)\.idl[">][^\n]*\n?', re.MULTILINE)
#: rosidl's ``@verbatim (language="comment", text="..." "...")`` annotations of an .idl file
_COMMENT = re.compile(
    r'[ \t]*@verbatim\s*\(\s*language\s*=\s*"comment"\s*,\s*text\s*=\s*'
    r'(?:"(?:[^"\\]|\\.)*"\s*)+\)[ \t]*\n?'
)


class DefinitionError(SarathiError):
    """A type whose definition cannot be found or read."""

    default_code = ErrorCode.INVALID_REQUEST


@dataclasses.dataclass(frozen=True)
class Definition:
    """The stored definition of one type.

    Attributes:
        type_name: ``pkg/kind/Name``.
        text: the concatenated definition (the type's own, then every used type's).
        rihs01: the type's REP 2011 hash, ``RIHS01_<64 hex digits>``.
        encoding: `MSG_ENCODING` (message types) or `IDL_ENCODING` (service and action types).
    """

    type_name: str
    text: str
    rihs01: str
    encoding: str = MSG_ENCODING


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/kind/Name`` -> (pkg, kind, Name); ``pkg/Name`` is a message.

    Raises:
        DefinitionError: not a type name.
    """
    parts = type_name.strip("/").split("/")
    if len(parts) == 2:
        parts.insert(1, "msg")
    if len(parts) != 3 or not all(parts) or parts[1] not in ("msg", "srv", "action"):
        raise DefinitionError(
            f"'{type_name}' is not a ROS 2 type name",
            hint="write pkg/msg/Name, pkg/srv/Name_Request or pkg/action/Name_Goal",
        )
    return parts[0], parts[1], parts[2]


def short_name(type_name: str) -> str:
    """``pkg/kind/Name`` -> ``pkg/Name``, the form used inside a definition."""
    pkg, _kind, name = split_type_name(type_name)
    return f"{pkg}/{name}"


def field_types(text: str, package: str) -> list[str]:
    """The non-primitive types the fields of a ``.msg`` text use, as ``pkg/msg/Name``, in order."""
    found: list[str] = []
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) < 2:
            continue
        base = tokens[0].split("[", 1)[0].split("<=", 1)[0]
        if base in PRIMITIVES:
            continue
        if "/" in base:
            pkg, kind, name = split_type_name(base)
        else:
            pkg, kind, name = package, "msg", base
        full = f"{pkg}/{kind}/{name}"
        if full not in found:
            found.append(full)
    return found


_SERVICE_SUFFIXES = ("_Request", "_Response", "_Event")
_ACTION_SUFFIXES = (
    "_Goal",
    "_Result",
    "_Feedback",
    "_FeedbackMessage",
    "_SendGoal_Request",
    "_SendGoal_Response",
    "_SendGoal_Event",
    "_GetResult_Request",
    "_GetResult_Response",
    "_GetResult_Event",
)


def _split_suffix(name: str, suffixes: Sequence[str]) -> tuple[str, str]:
    for suffix in sorted(suffixes, key=len, reverse=True):
        if name.endswith(suffix) and len(name) > len(suffix):
            return name[: -len(suffix)], suffix
    raise DefinitionError(
        f"'{name}' is not a type derived from a service or an action",
        hint=f"such names end in one of: {', '.join(suffixes)}",
    )


#: A field of a struct rosidl writes no file for: (name, IDL type or ``pkg/kind/Name``, at most one).
WrapperField = tuple[str, str, bool]


def idl_source(type_name: str) -> tuple[str, list[WrapperField] | None]:
    """Where rosidl describes a type: the resource name of the interface whose ``.idl`` and
    ``.json`` files hold it (``pkg/msg/Name`` itself; ``pkg/srv/Foo`` for ``Foo_Request``,
    ``pkg/action/Bar`` for ``Bar_Goal``...) and, for the types rosidl derives without a struct in
    that file (``Foo_Event``, ``Bar_SendGoal_Request``, ...), their fixed fields (else None).

    Raises:
        DefinitionError: not a type name, or none that a service or an action has.
    """
    pkg, kind, name = split_type_name(type_name)
    if kind == "msg":
        return f"{pkg}/msg/{name}", None
    base, suffix = _split_suffix(name, _SERVICE_SUFFIXES if kind == "srv" else _ACTION_SUFFIXES)
    own = f"{pkg}/{kind}/{base}"

    def event(service: str) -> list[WrapperField]:
        """rosidl's service event: the introspection info and at most one request and one response."""
        return [
            ("info", _EVENT_INFO, False),
            ("request", f"{service}_Request", True),
            ("response", f"{service}_Response", True),
        ]

    wrappers: dict[str, list[WrapperField]] = (
        {"_Event": event(own)}
        if kind == "srv"
        else {
            "_SendGoal_Request": [("goal_id", _UUID, False), ("goal", f"{own}_Goal", False)],
            "_SendGoal_Response": [("accepted", "boolean", False), ("stamp", _TIME, False)],
            "_GetResult_Request": [("goal_id", _UUID, False)],
            "_GetResult_Response": [("status", "int8", False), ("result", f"{own}_Result", False)],
            "_FeedbackMessage": [("goal_id", _UUID, False), ("feedback", f"{own}_Feedback", False)],
            "_SendGoal_Event": event(f"{own}_SendGoal"),
            "_GetResult_Event": event(f"{own}_GetResult"),
        }
    )
    return own, wrappers.get(suffix)


def _idl_module(structs: Sequence[tuple[str, list[WrapperField]]]) -> str:
    """IDL text of structs of one package and kind (``pkg/kind/Name`` -> fields), as rosidl's files nest them."""
    pkg, kind, _name = split_type_name(structs[0][0])
    lines = [f"module {pkg} {{", f"  module {kind} {{"]
    for type_name, fields in structs:
        lines.append(f"    struct {split_type_name(type_name)[2]} {{")
        for field, field_type, at_most_one in fields:
            idl_type = field_type.replace("/", "::")
            lines.append(f"      {f'sequence<{idl_type}, 1>' if at_most_one else idl_type} {field};")
        lines.append("    };")
    lines += ["  };", "};"]
    return "\n".join(lines) + "\n"


def plain_idl(idl: str) -> str:
    """An IDL text as a bag keeps it: without ``#include`` lines (which the ``rosbags`` parser
    does not take; what they include is a part of its own) and rosidl's comment annotations
    (documentation only, with which the ``rosbags`` parser takes five times as long)."""
    return _COMMENT.sub("", _INCLUDE.sub("", idl))


class MessageDefinitions:
    """Finds and composes type definitions from the installed interface files (cached, thread-safe).

    Args:
        prefixes: install prefixes whose ``share/<pkg>/`` hold the interface files; default
            the entries of ``AMENT_PREFIX_PATH``.
    """

    def __init__(self, prefixes: Sequence[str | os.PathLike[str]] | None = None) -> None:
        if prefixes is None:
            prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
        self._prefixes = [pathlib.Path(p) for p in prefixes]
        self._cache: dict[str, Definition] = {}
        self._lock = threading.Lock()

    def _file(self, pkg: str, kind: str, name: str, suffix: str) -> pathlib.Path:
        for prefix in self._prefixes:
            path = prefix / "share" / pkg / kind / f"{name}{suffix}"
            if path.is_file():
                return path
        raise DefinitionError(
            f"no {kind}/{name}{suffix} of package {pkg} is installed",
            hint=f"searched share/{pkg}/{kind}/ under {', '.join(map(str, self._prefixes)) or 'nothing'}; "
            "source the workspace (./sarathi exec ...) so that AMENT_PREFIX_PATH names it",
        )

    def own_text(self, type_name: str) -> tuple[str, list[str]]:
        """A message type's own ``.msg`` text and the types its fields use (``pkg/msg/Name``).

        Raises:
            DefinitionError: not a message type, or not installed.
        """
        pkg, kind, name = split_type_name(type_name)
        if kind != "msg":
            raise DefinitionError(
                f"{type_name} has no .msg text",
                hint="the types of services and actions are described in IDL: use definition()",
            )
        text = self._file(pkg, kind, name, ".msg").read_text()
        return text, field_types(text, pkg)

    def idl_text(self, resource: str) -> tuple[str, list[str]]:
        """The text of the installed ``.idl`` file `resource` (``pkg/kind/Name``) as a bag keeps it
        (`plain_idl`), and the resources its ``#include`` lines name."""
        pkg, kind, name = split_type_name(resource)
        text = self._file(pkg, kind, name, ".idl").read_text()
        return plain_idl(text), _INCLUDE.findall(text)

    def definition(self, type_name: str) -> Definition:
        """The full definition of `type_name` (its text, then every used type's) and its hash.

        Raises:
            DefinitionError: the type, one it uses, or its hash is not installed.
        """
        pkg, kind, name = split_type_name(type_name)
        full = f"{pkg}/{kind}/{name}"
        with self._lock:
            if full in self._cache:
                return self._cache[full]
        if kind == "msg" and not _CHAR_FIELD.search(text := self._msg_text(full)):
            definition = Definition(full, text, self.type_hash(full), MSG_ENCODING)
        else:
            definition = Definition(full, self._idl_text(full), self.type_hash(full), IDL_ENCODING)
        with self._lock:
            self._cache[full] = definition
        return definition

    @staticmethod
    def _used_parts(
        pending: list[str], read: Callable[[str], tuple[str, list[str]]], header: Callable[[str], str], seen: set[str]
    ) -> str:
        """Each of `pending` and what it uses in turn (`read`: its text and what it uses), once each
        and not those `seen`, after the separator and its `header` line."""
        parts = []
        while pending:
            used = pending.pop(0)
            if used in seen:
                continue
            seen.add(used)
            text, more = read(used)
            parts.append(f"{SEPARATOR}\n{header(used)}\n{text.rstrip(chr(10))}\n")
            pending.extend(more)
        return "".join(parts)

    def _msg_text(self, type_name: str) -> str:
        text, pending = self.own_text(type_name)
        used_parts = self._used_parts(pending, self.own_text, lambda used: f"MSG: {short_name(used)}", {type_name})
        return text.rstrip("\n") + "\n" + used_parts

    def _idl_text(self, type_name: str) -> str:
        """The type's part first: the structs rosidl derives it with, or its interface's .idl file;
        then every .idl file these use, each once."""
        resource, fields = idl_source(type_name)
        parts: list[str] = []
        pending = [resource] if fields is None else []
        if fields is not None:
            structs, todo = [], [(type_name, fields)]
            while todo:  # the derived structs it needs (an event's request...)
                struct = todo.pop(0)
                structs.append(struct)
                for _field, field_type, _at_most_one in struct[1]:
                    if "/" not in field_type:
                        continue
                    used, more = idl_source(field_type)
                    if more is None:
                        pending.append(used)
                    elif all(field_type != known for known, _f in structs + todo):
                        todo.append((field_type, more))
            parts.append(f"{SEPARATOR}\nIDL: {type_name}\n{_idl_module(structs[::-1])}")
        return "".join(parts) + self._used_parts(pending, self.idl_text, lambda used: f"IDL: {used}", set())

    def type_hash(self, type_name: str) -> str:
        """The RIHS01 hash rosidl computed for `type_name` (from the interface's ``.json``).

        Raises:
            DefinitionError: no type description names the type.
        """
        pkg, kind, name = split_type_name(type_name)
        resource, _fields = idl_source(f"{pkg}/{kind}/{name}")
        path = self._file(*split_type_name(resource), ".json")
        try:
            hashes = json.loads(path.read_text())["type_hashes"]
            return next(h["hash_string"] for h in hashes if h["type_name"] == f"{pkg}/{kind}/{name}")
        except (OSError, ValueError, KeyError, TypeError, StopIteration) as exc:
            raise DefinitionError(
                f"{path} gives no type hash of {pkg}/{kind}/{name} ({type(exc).__name__})",
                hint="rebuild the interface package with ROS 2 Jazzy's rosidl",
            ) from exc
