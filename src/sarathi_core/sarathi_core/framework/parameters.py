"""Declarative parameter specifications shared by every component.

A `ParameterSpec` is the single source of a tunable's name, type, default,
description and limits; the component node turns it into a ROS parameter with a
descriptor, and validates every new value with `ParameterSpec.check`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

Value = bool | int | float | str | list


@dataclasses.dataclass(frozen=True)
class ParameterSpec:
    """One tunable of a component or plugin.

    Attributes:
        name: ROS parameter name (snake_case, unit suffix where it has one).
        default: default value; its Python type is the parameter's type.
        description: one sentence, with the unit.
        min_value, max_value: inclusive range for numbers.
        choices: allowed values for strings.
        read_only: cannot change after start (e.g. a port the node is bound to).
        persist: remember run-time changes in the settings file.
    """

    name: str
    default: Value
    description: str
    min_value: float | None = None
    max_value: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False
    persist: bool = True

    @property
    def type_name(self) -> str:
        """The type in words: 'an integer', 'a number', 'true or false', 'a string', 'a list'."""
        return {bool: "true or false", int: "an integer", float: "a number", str: "a string"}.get(
            type(self.default), "a list"
        )

    @property
    def allowed(self) -> str:
        """The allowed values in words, e.g. 'from 0.001 to 0.5', or ''."""
        if self.choices:
            return "one of: " + ", ".join(self.choices)
        if self.min_value is not None and self.max_value is not None:
            return f"from {self.min_value:g} to {self.max_value:g}"
        if self.min_value is not None:
            return f"at least {self.min_value:g}"
        if self.max_value is not None:
            return f"at most {self.max_value:g}"
        return ""

    def check(self, value: Any) -> str | None:
        """None if `value` is acceptable, else the reason it is not."""
        expected = type(self.default)
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, expected) or (expected is int and isinstance(value, bool)):
            return f"'{self.name}' takes {self.type_name}, got {value!r}"
        if isinstance(value, float) and not math.isfinite(value):
            return f"'{self.name}' must be a finite number, got {value!r}"
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if self.min_value is not None and value < self.min_value:
                return f"'{self.name}' = {value} is below its minimum {self.min_value}"
            if self.max_value is not None and value > self.max_value:
                return f"'{self.name}' = {value} is above its maximum {self.max_value}"
        if self.choices is not None and value not in self.choices:
            return f"'{self.name}' = {value!r} is not one of: {', '.join(self.choices)}"
        return None

    def coerce(self, value: Any) -> Value:
        """`value` converted to this parameter's type where that loses nothing (int -> float)."""
        if isinstance(self.default, float) and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        return value
