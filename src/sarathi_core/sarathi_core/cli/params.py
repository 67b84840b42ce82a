"""``sarathi param``: what ``ros2 param`` does, with type checks and clear refusals."""

from __future__ import annotations

import math
from typing import Any

import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.ros.graph import GraphClient

TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: "bool",
    ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BOOL_ARRAY: "bool[]",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer[]",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double[]",
    ParameterType.PARAMETER_STRING_ARRAY: "string[]",
    ParameterType.PARAMETER_NOT_SET: "not set",
}


class ParamCliError(SarathiError):
    default_code = ErrorCode.INVALID_PARAMETER


def value_of(value: ParameterValue) -> Any:
    return {
        ParameterType.PARAMETER_BOOL: lambda v: v.bool_value,
        ParameterType.PARAMETER_INTEGER: lambda v: v.integer_value,
        ParameterType.PARAMETER_DOUBLE: lambda v: v.double_value,
        ParameterType.PARAMETER_STRING: lambda v: v.string_value,
        ParameterType.PARAMETER_BOOL_ARRAY: lambda v: list(v.bool_array_value),
        ParameterType.PARAMETER_INTEGER_ARRAY: lambda v: list(v.integer_array_value),
        ParameterType.PARAMETER_DOUBLE_ARRAY: lambda v: list(v.double_array_value),
        ParameterType.PARAMETER_STRING_ARRAY: lambda v: list(v.string_array_value),
    }.get(value.type, lambda v: None)(value)


def parameter_value(text: str, type_id: int, name: str) -> ParameterValue:
    """`text` (YAML) as a ParameterValue of the declared type; refuses what does not fit."""
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError:
        raw = text
    wanted = TYPE_NAMES.get(type_id, "?")
    out = ParameterValue(type=type_id)
    article = "an" if wanted[0] in "aeiou" else "a"
    bad = ParamCliError(
        f"{name} takes {article} {wanted}; {text!r} is not one",
        hint={
            "bool": "use true or false",
            "integer": "use a whole number, e.g. 5",
            "double": "use a number, e.g. 0.5",
            "string": "quote it if it looks like a number",
        }.get(wanted, "give a YAML list, e.g. [1, 2]"),
    )
    scalar = {
        ParameterType.PARAMETER_BOOL: bool,
        ParameterType.PARAMETER_INTEGER: int,
        ParameterType.PARAMETER_DOUBLE: float,
        ParameterType.PARAMETER_STRING: str,
    }
    if type_id in scalar:
        kind = scalar[type_id]
        if kind is str:
            raw = text
        elif kind is float and isinstance(raw, int) and not isinstance(raw, bool):
            raw = float(raw)
        if not isinstance(raw, kind) or (kind is int and isinstance(raw, bool)):
            raise bad
        setattr(out, {bool: "bool_value", int: "integer_value", float: "double_value", str: "string_value"}[kind], raw)
        return out
    arrays = {
        ParameterType.PARAMETER_BOOL_ARRAY: (bool, "bool_array_value"),
        ParameterType.PARAMETER_INTEGER_ARRAY: (int, "integer_array_value"),
        ParameterType.PARAMETER_DOUBLE_ARRAY: (float, "double_array_value"),
        ParameterType.PARAMETER_STRING_ARRAY: (str, "string_array_value"),
    }
    if type_id not in arrays or not isinstance(raw, list):
        raise bad
    kind, field = arrays[type_id]
    items = [float(v) if kind is float and isinstance(v, int) and not isinstance(v, bool) else v for v in raw]
    if not all(isinstance(v, kind) and not (kind is not bool and isinstance(v, bool)) for v in items):
        raise bad
    setattr(out, field, items)
    return out


def _describe(graph: GraphClient, node: str, name: str):
    names = graph.list_parameters(node)
    if name not in names:
        short = node.rsplit("/", 1)[-1]
        raise ParamCliError(
            f"{short} has no parameter '{name}'",
            hint=f"its parameters: {', '.join(n for n in names if n != 'use_sim_time')}; "
            f"see './sarathi param list {short}'",
        )
    return graph.describe_parameters(node, [name])[0]


def get(graph: GraphClient, node: str, name: str) -> str:
    _describe(graph, node, name)
    value = value_of(graph.get_parameters(node, [name])[0])
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def set_(graph: GraphClient, node: str, name: str, text: str) -> str:
    descriptor = _describe(graph, node, name)
    if descriptor.read_only:
        raise ParamCliError(
            f"{name} is read-only: it is fixed when the component starts",
            hint="set it in the system config and restart the component",
        )
    value = parameter_value(text, descriptor.type, name)
    if value.type == ParameterType.PARAMETER_DOUBLE and not math.isfinite(value.double_value):
        raise ParamCliError(f"{name} must be a finite number, not {text}", hint=_range_hint(descriptor))
    short = node.rsplit("/", 1)[-1]
    ok, reason = graph.set_parameter(node, ParameterMsg(name=name, value=value))
    if not ok:
        reason, _, component_hint = reason.partition(" (hint: ")
        hint = (
            component_hint.rstrip(")")
            or _range_hint(descriptor)
            or f"'./sarathi param list {short}' shows the allowed values"
        )
        if name == "plugin":
            hint = "'./sarathi plugins' lists the installed plugins"
        raise ParamCliError(f"{short} refused {name} = {text}: {reason}", hint=hint)
    return f"{name} = {get(graph, node, name)} (remembered for the next start)"


def forget(graph: GraphClient, node: str) -> str:
    from std_srvs.srv import Trigger

    graph.settle(node, Trigger, f"{node}/forget_settings")
    return graph.call(Trigger, f"{node}/forget_settings", Trigger.Request()).message


def _range_hint(descriptor) -> str:
    for r in list(descriptor.floating_point_range) + list(descriptor.integer_range):
        return f"allowed: {r.from_value} .. {r.to_value}"
    return ""


def list_table(graph: GraphClient, node: str) -> str:
    names = [n for n in graph.list_parameters(node) if n != "use_sim_time"]
    descriptors = graph.describe_parameters(node, names)
    values = graph.get_parameters(node, names)
    rows = []
    for name, descriptor, value in zip(names, descriptors, values):
        limits = _range_hint(descriptor).removeprefix("allowed: ")
        flags = " (read-only)" if descriptor.read_only else ""
        rows.append(
            (name, TYPE_NAMES.get(descriptor.type, "?"), repr(value_of(value)), limits, descriptor.description + flags)
        )
    head = ("NAME", "TYPE", "VALUE", "RANGE", "DESCRIPTION")
    widths = [max(len(head[i]), *(len(r[i]) for r in rows)) if rows else len(head[i]) for i in range(4)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths + [0])).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths + [0])).rstrip() for r in rows]
    return "\n".join(lines)
