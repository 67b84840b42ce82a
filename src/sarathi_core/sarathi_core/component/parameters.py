"""A component's parameters on the ROS side: declared from `ParameterSpec` lists with
descriptors, every new value checked before it is set, and run-time changes remembered in
the component's settings file (`sarathi_core.framework.settings`) and applied again on the
next start."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from sarathi_core.framework.errors import ErrorCode
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import discover
from sarathi_core.framework.status import LastError
from sarathi_msgs.msg import Event


def _parameter_type(value: Any) -> Parameter.Type:
    if isinstance(value, list):
        if all(isinstance(v, bool) for v in value) and value:
            return Parameter.Type.BOOL_ARRAY
        if all(isinstance(v, int) and not isinstance(v, bool) for v in value) and value:
            return Parameter.Type.INTEGER_ARRAY
        if all(isinstance(v, str) for v in value) and value:
            return Parameter.Type.STRING_ARRAY
        return Parameter.Type.DOUBLE_ARRAY
    return Parameter.Type.from_parameter_value(value)


def descriptor_for(spec: ParameterSpec, name: str | None = None) -> ParameterDescriptor:
    """A ROS parameter descriptor for `spec` (description, type, range, read-only)."""
    description = spec.description
    if spec.choices:
        description += f" One of: {', '.join(spec.choices)}."
    descriptor = ParameterDescriptor(
        name=name or spec.name,
        type=_parameter_type(spec.default).value,
        description=description,
        read_only=spec.read_only,
    )
    if isinstance(spec.default, float) and (spec.min_value is not None or spec.max_value is not None):
        descriptor.floating_point_range = [
            FloatingPointRange(
                from_value=float(spec.min_value if spec.min_value is not None else -1e300),
                to_value=float(spec.max_value if spec.max_value is not None else 1e300),
                step=0.0,
            )
        ]
    elif (
        isinstance(spec.default, int)
        and not isinstance(spec.default, bool)
        and (spec.min_value is not None or spec.max_value is not None)
    ):
        descriptor.integer_range = [
            IntegerRange(
                from_value=int(spec.min_value if spec.min_value is not None else -(2**62)),
                to_value=int(spec.max_value if spec.max_value is not None else 2**62),
                step=0,
            )
        ]
    return descriptor


class ParametersMixin:
    """The parameter side of `Component` (mixed into it; uses its state, settings and `emit`)."""

    @classmethod
    def parameter_specs(cls) -> tuple[ParameterSpec, ...]:
        """The component's own tunables, with ``plugin`` first if it has a plugin group."""
        specs = cls.PARAMETERS
        if cls.PLUGIN_INTERFACE is not None:
            plugin = ParameterSpec(
                "plugin",
                cls.DEFAULT_PLUGIN,
                f"Plugin of group '{cls.PLUGIN_INTERFACE.GROUP}' that does this component's work. "
                "Changing it on an idle component reloads the plugin.",
            )
            specs = (plugin,) + specs
        return specs

    def param(self, name: str) -> Any:
        """Current value of a component parameter (or ``<plugin>.<name>``)."""
        return self.get_parameter(name).value

    def _apply_remembered(self, specs: Mapping[str, ParameterSpec]) -> None:
        remembered = self._settings.values
        updates = []
        for name, value in remembered.items():
            spec = specs.get(name)
            if spec is None or spec.read_only:
                continue
            value = spec.coerce(value)
            reason = spec.check(value)
            if reason is not None:
                self.get_logger().warning(f"ignoring remembered setting: {reason}")
                continue
            updates.append(Parameter(name, _parameter_type(value), value))
        if updates:
            self._quiet_parameters = True
            try:
                for update, result in zip(updates, self.set_parameters(updates)):
                    if not result.successful:
                        self.get_logger().warning(f"ignoring remembered setting {update.name}: {result.reason}")
            finally:
                self._quiet_parameters = False
            self.get_logger().info(
                f"applied remembered settings from {self._settings.path}: " + ", ".join(u.name for u in updates)
            )

    def _warn_unknown_overrides(self) -> None:
        declared = set(self._specs)
        prefixes = tuple(f"{name}." for name in discover(self.state.plugin_group)) if self.PLUGIN_INTERFACE else ()
        unknown = sorted(
            n
            for n in self._parameter_overrides
            if n not in declared and not n.startswith(prefixes) and n != "use_sim_time"
        )
        for name in unknown:
            self.emit(
                Event.WARN,
                "unknown_parameter",
                ErrorCode.INVALID_PARAMETER,
                f"{self.COMPONENT} has no parameter '{name}'; it is ignored",
                f"parameters of {self.COMPONENT}: {', '.join(sorted(declared))}",
            )

    def _declare(self, name: str, spec: ParameterSpec) -> None:
        """Declare one parameter; a config value it refuses is reported and the default used."""
        try:
            self.declare_parameter(name, spec.default, descriptor_for(spec, name))
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            given = self._parameter_overrides.get(name)
            event = self.emit(
                Event.ERROR,
                "config_value_rejected",
                ErrorCode.INVALID_PARAMETER,
                f"{self.COMPONENT}: configured {name} = {given.value if given else '?'!r} "
                f"is refused ({exc}); using the default {spec.default!r}",
                f"fix {name} in the system config: {spec.description}",
            )
            self.state.last_error = LastError(ErrorCode.INVALID_PARAMETER, event.error.message, event.error.hint)
            self.declare_parameter(name, spec.default, descriptor_for(spec, name), ignore_override=True)

    def _spec(self, name: str) -> ParameterSpec | None:
        return self._specs.get(name) or self._plugin_specs.get(name)

    def _check_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            spec = self._spec(parameter.name)
            if spec is None:
                continue
            reason = spec.check(parameter.value)
            if reason is None and parameter.name == "plugin" and not (self._quiet_parameters or self._declaring):
                reason = self._check_plugin_switch(parameter.value)
            if reason is None:
                reason = self.check_parameter(parameter.name, parameter.value)
            if reason is not None:
                self.get_logger().warning(f"rejected {parameter.name}={parameter.value!r}: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def check_parameter(self, name: str, value: Any) -> str | None:
        """Cross-field checks of a subclass: the reason `value` is refused, or None."""
        return None

    def _parameters_changed(self, parameters: list[Parameter]) -> None:
        changed = {p.name: p.value for p in parameters if self._spec(p.name) is not None}
        if not changed or self._declaring:
            return
        if not self._quiet_parameters:
            persistent = {n: v for n, v in changed.items() if self._spec(n).persist and not self._spec(n).read_only}
            if persistent:
                self._settings.remember(persistent)
            for name, value in changed.items():
                self.emit(
                    Event.INFO,
                    "parameter_changed",
                    message=f"{name} = {value!r}",
                    data={"name": name, "value": repr(value)},
                )
        if "plugin" in changed and self.PLUGIN_INTERFACE is not None:
            self.state.plugin = changed["plugin"]
            if self.plugin is not None:
                self._switch_plugin(changed["plugin"])
        prefix = f"{self.state.plugin}."
        for name, value in changed.items():
            if self.plugin is not None and name.startswith(prefix):
                self.plugin.on_parameter_changed(name[len(prefix) :], value)
        self.on_parameters_changed(changed)
        self.publish_status()

    def on_parameters_changed(self, changed: dict[str, Any]) -> None:
        """Hook: parameters (name -> new value) changed; apply those that take effect live."""

    def _on_forget_settings(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._settings.forget()
        response.success = True
        response.message = (
            f"forgot the remembered settings of {self.COMPONENT} "
            f"({self._settings.path}); values stay until the next start"
        )
        return response
