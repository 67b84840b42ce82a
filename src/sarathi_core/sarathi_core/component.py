"""The base lifecycle node of every Sarathi component.

A component is an rclpy lifecycle node under ``/sarathi`` that

- loads its algorithm as a plugin named by the ``plugin`` parameter, from the
  entry-point group of its interface; switching the parameter on an idle
  component reloads the plugin in the running process;
- declares its tunables from `ParameterSpec` lists (its own, and its plugin's as
  ``<plugin>.<name>``), checks every new value and remembers run-time changes in
  its settings file, applied again on the next start;
- reports its `ComponentStatus` on ``~/get_status``, ``/sarathi/component_status``
  and ``/diagnostics``, and its events on ``/sarathi/events``;
- publishes the requests it receives — action goals, cancels and results, and calls of
  the services in `introspection.RECORDED_SERVICES` — as service events
  (``.../_service_event``), so that a recording holds them (`sarathi_core.ros.introspection`).

Subclasses set the class attributes and fill in the ``on_*_component`` hooks and
their public interface; they keep algorithms out of the node (see STYLE.md).
"""

from __future__ import annotations

import collections
import contextlib
import functools
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from typing import Any, ClassVar

from diagnostic_msgs.msg import DiagnosticArray, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sarathi_msgs.msg import ComponentStatus, Event
from sarathi_msgs.srv import GetStatus
from std_srvs.srv import Trigger

from sarathi_core.framework.errors import (ErrorCode, NotReadyError, PluginError, SarathiError)
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import Plugin, PluginContext, discover, load_plugin_class
from sarathi_core.framework.settings import SettingsStore, state_dir
from sarathi_core.framework.status import Activity, ComponentState, LastError
from sarathi_core.ros.messages import diagnostic_status, error_from_exception, error_msg, status_msg

NAMESPACE = "/sarathi"
EVENTS_TOPIC = "/sarathi/events"
STATUS_TOPIC = "/sarathi/component_status"
#: /joint_states and /sarathi/joint_estimate thinned to SLOW_RATE_HZ, for the components that need
#: the current state but not every sample (a 250 Hz subscription costs an rclpy process ~12 % of a core)
SLOW_JOINT_STATES_TOPIC = "/sarathi/joint_states_slow"
SLOW_ESTIMATE_TOPIC = "/sarathi/joint_estimate_slow"
SLOW_RATE_HZ = 50.0


class Thinned:
    """Passes a stream on at most every 1/`rate_hz` s (the first message at once)."""

    def __init__(self, rate_hz: float = SLOW_RATE_HZ) -> None:
        self._period_s, self._next_s = 1.0 / rate_hz, 0.0

    def due(self) -> bool:
        now = time.monotonic()
        if now < self._next_s:
            return False
        # keep the rate against jitter, but never burst after a pause
        self._next_s = max(self._next_s + self._period_s, now + 0.5 * self._period_s)
        return True

#: Latched: a late subscriber gets every component's latest status.
STATUS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Latched too: an event raised before a subscriber was discovered still reaches it.
EVENTS_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)

_TRANSITION_OK = TransitionCallbackReturn.SUCCESS
_UNCONFIGURED, _INACTIVE, _ACTIVE, _FINALIZED = (1, "unconfigured"), (2, "inactive"), (3, "active"), \
    (4, "finalized")
#: transition -> (state after success, state after failure), lifecycle_msgs/State ids and labels
_ENDS_IN = {
    "configure": (_INACTIVE, _UNCONFIGURED), "activate": (_ACTIVE, _INACTIVE),
    "deactivate": (_INACTIVE, _ACTIVE), "cleanup": (_UNCONFIGURED, _INACTIVE),
    "shutdown": (_FINALIZED, _FINALIZED),
}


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
        name=name or spec.name, type=_parameter_type(spec.default).value,
        description=description, read_only=spec.read_only,
    )
    if isinstance(spec.default, float) and (spec.min_value is not None or spec.max_value is not None):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min_value if spec.min_value is not None else -1e300),
            to_value=float(spec.max_value if spec.max_value is not None else 1e300), step=0.0)]
    elif isinstance(spec.default, int) and not isinstance(spec.default, bool) and (
            spec.min_value is not None or spec.max_value is not None):
        descriptor.integer_range = [IntegerRange(
            from_value=int(spec.min_value if spec.min_value is not None else -(2**62)),
            to_value=int(spec.max_value if spec.max_value is not None else 2**62), step=0)]
    return descriptor


class Component(LifecycleNode):
    """Base class of the framework's component nodes.

    Class attributes:
        COMPONENT: node name, e.g. ``path_planner``.
        PLUGIN_INTERFACE: the `Plugin` interface its plugins implement, or None.
        DEFAULT_PLUGIN: plugin loaded when neither config nor settings name one.
        PARAMETERS: the component's own tunables.
        INPUT_PRIORITY: SCHED_FIFO priority of the `fast_subscription` thread (0: normal scheduling).
    """

    COMPONENT: ClassVar[str] = ""
    PLUGIN_INTERFACE: ClassVar[type[Plugin] | None] = None
    DEFAULT_PLUGIN: ClassVar[str] = ""
    PARAMETERS: ClassVar[tuple[ParameterSpec, ...]] = ()
    STATUS_PERIOD_S: ClassVar[float] = 1.0
    INPUT_PRIORITY: ClassVar[int] = 0

    def __init__(self, **kwargs: Any) -> None:
        kwargs.setdefault("namespace", NAMESPACE)
        super().__init__(self.COMPONENT, **kwargs)
        group = self.PLUGIN_INTERFACE.GROUP if self.PLUGIN_INTERFACE else ""
        self.state = ComponentState(name=self.COMPONENT, plugin_group=group)
        self.plugin: Plugin | None = None
        self._request_plugins: dict[str, Plugin] = {}      # other plugins named by requests
        self._fast_input = None                             # side node for high-rate subscriptions
        self._plugin_specs: dict[str, ParameterSpec] = {}   # full name -> spec
        self._specs: dict[str, ParameterSpec] = {s.name: s for s in self.parameter_specs()}
        self._events: collections.deque[Event] = collections.deque(maxlen=100)
        self._quiet_parameters = False    # applying remembered settings: do not re-persist
        self._declaring = False
        self._settings = SettingsStore.for_component(self.COMPONENT)

        self._events_pub = self.create_publisher(Event, EVENTS_TOPIC, EVENTS_QOS)
        self._status_pub = self.create_publisher(ComponentStatus, STATUS_TOPIC, STATUS_QOS)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_service(GetStatus, "~/get_status", self._on_get_status)
        self.create_service(Trigger, "~/forget_settings", self._on_forget_settings)

        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._parameters_changed)
        self._declaring = True    # declarations are not changes: no hooks, nothing remembered
        try:
            for spec in self._specs.values():
                self._declare(spec.name, spec)
            self._apply_remembered(self._specs)
        finally:
            self._declaring = False
        self._warn_unknown_overrides()
        if self._settings.load_error:
            self.emit(Event.WARN, "settings_damaged", ErrorCode.INVALID_PARAMETER,
                      self._settings.load_error, "the component started with defaults")
        self.state.plugin = self.plugin_name
        self.state.available_plugins = list(discover(group)) if group else []
        self._status_timer = self.create_timer(self.STATUS_PERIOD_S, self.publish_status)
        self.publish_status()

    # ----------------------------------------------------------------- parameters
    @classmethod
    def parameter_specs(cls) -> tuple[ParameterSpec, ...]:
        """The component's own tunables, with ``plugin`` first if it has a plugin group."""
        specs = cls.PARAMETERS
        if cls.PLUGIN_INTERFACE is not None:
            plugin = ParameterSpec(
                "plugin", cls.DEFAULT_PLUGIN,
                f"Plugin of group '{cls.PLUGIN_INTERFACE.GROUP}' that does this component's work. "
                "Changing it on an idle component reloads the plugin.")
            specs = (plugin,) + specs
        return specs

    @property
    def plugin_name(self) -> str:
        return self.get_parameter("plugin").value if self.PLUGIN_INTERFACE else ""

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
                        self.get_logger().warning(
                            f"ignoring remembered setting {update.name}: {result.reason}")
            finally:
                self._quiet_parameters = False
            self.get_logger().info(
                f"applied remembered settings from {self._settings.path}: "
                + ", ".join(u.name for u in updates))

    def _warn_unknown_overrides(self) -> None:
        declared = set(self._specs)
        prefixes = tuple(f"{name}." for name in discover(self.state.plugin_group)) \
            if self.PLUGIN_INTERFACE else ()
        unknown = sorted(n for n in self._parameter_overrides
                         if n not in declared and not n.startswith(prefixes)
                         and n != "use_sim_time")
        for name in unknown:
            self.emit(Event.WARN, "unknown_parameter", ErrorCode.INVALID_PARAMETER,
                      f"{self.COMPONENT} has no parameter '{name}'; it is ignored",
                      f"parameters of {self.COMPONENT}: {', '.join(sorted(declared))}")

    def _declare(self, name: str, spec: ParameterSpec) -> None:
        """Declare one parameter; a config value it refuses is reported and the default used."""
        try:
            self.declare_parameter(name, spec.default, descriptor_for(spec, name))
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            given = self._parameter_overrides.get(name)
            event = self.emit(Event.ERROR, "config_value_rejected", ErrorCode.INVALID_PARAMETER,
                              f"{self.COMPONENT}: configured {name} = {given.value if given else '?'!r} "
                              f"is refused ({exc}); using the default {spec.default!r}",
                              f"fix {name} in the system config: {spec.description}")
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
            if reason is None and parameter.name == "plugin" and not (
                    self._quiet_parameters or self._declaring):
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
            persistent = {n: v for n, v in changed.items()
                          if self._spec(n).persist and not self._spec(n).read_only}
            if persistent:
                self._settings.remember(persistent)
            for name, value in changed.items():
                self.emit(Event.INFO, "parameter_changed", message=f"{name} = {value!r}",
                          data={"name": name, "value": repr(value)})
        if "plugin" in changed and self.PLUGIN_INTERFACE is not None:
            self.state.plugin = changed["plugin"]
            if self.plugin is not None:
                self._switch_plugin(changed["plugin"])
        prefix = f"{self.state.plugin}."
        for name, value in changed.items():
            if self.plugin is not None and name.startswith(prefix):
                self.plugin.on_parameter_changed(name[len(prefix):], value)
        self.on_parameters_changed(changed)
        self.publish_status()

    def on_parameters_changed(self, changed: dict[str, Any]) -> None:
        """Hook: parameters (name -> new value) changed; apply those that take effect live."""

    # -------------------------------------------------------------------- plugins
    def _check_plugin_switch(self, name: str) -> str | None:
        if self.state.activity == Activity.BUSY:
            return (f"{self.COMPONENT} is busy ({self.state.detail}); switch plugins when it is "
                    "idle, or cancel the goal first")
        try:
            load_plugin_class(self.state.plugin_group, name, self.PLUGIN_INTERFACE)
        except PluginError as exc:
            return str(exc)
        return None

    def _load_plugin(self, name: str) -> None:
        """Import, instantiate and configure plugin `name`; declare its parameters."""
        cls, info = load_plugin_class(self.state.plugin_group, name, self.PLUGIN_INTERFACE)
        specs = {f"{name}.{s.name}": s for s in cls.parameters}
        self._plugin_specs.update(specs)
        self._declaring = True
        try:
            for full, spec in specs.items():
                if not self.has_parameter(full):
                    self._declare(full, spec)
            self._apply_remembered(specs)
        finally:
            self._declaring = False
        plugin = cls()
        context = PluginContext(
            component=self.COMPONENT,
            parameters={s.name: self.param(full) for full, s in specs.items()}
            | {s.name: self.param(s.name) for s in self.PARAMETERS},
            state_dir=state_dir(),
            logger=_plugin_logger(self, name),
        )
        try:
            plugin.configure(context)
        except SarathiError:
            raise
        except Exception as exc:
            self.get_logger().error(f"plugin {name} failed to configure:\n{traceback.format_exc()}")
            raise PluginError(f"plugin '{name}' failed to configure: {type(exc).__name__}: {exc}",
                              hint="see the component's log for the traceback") from exc
        self.plugin = plugin
        self.state.plugin, self.state.plugin_version = name, info.version
        self.state.plugin_loaded = True
        self.state.available_plugins = list(discover(self.state.plugin_group))
        self.emit(Event.INFO, "plugin_loaded", message=f"loaded plugin {name} {info.version}",
                  data={"plugin": name, "distribution": info.distribution})

    def _unload_plugin(self) -> None:
        self._drop_request_plugins()
        plugin, self.plugin = self.plugin, None
        self.state.plugin_loaded = False
        if plugin is None:
            return
        try:
            plugin.shutdown()
        except Exception:  # a plugin's bug must not stop the component
            self.get_logger().error(f"plugin shutdown failed:\n{traceback.format_exc()}")
        for full in list(self._plugin_specs):
            if self.has_parameter(full):
                self.undeclare_parameter(full)
        self._plugin_specs.clear()

    def _switch_plugin(self, name: str) -> None:
        """Replace the loaded plugin by `name` in the running process."""
        was_active = self.is_active
        old = self.state.plugin
        if was_active and self.plugin is not None:
            self.plugin.deactivate()
        self._unload_plugin()
        try:
            self._load_plugin(name)
            if was_active:
                self.plugin.activate()
        except SarathiError as exc:
            self.state.fail(exc)
            self.emit(Event.ERROR, "plugin_load_failed", exc.code, exc.message, exc.hint)
            return
        self.state.clear_error()
        self.state.activity = Activity.IDLE if was_active else Activity.INACTIVE
        self.emit(Event.INFO, "plugin_switched", message=f"switched plugin {old} -> {name}")
        self.on_plugin_switched()

    def on_plugin_switched(self) -> None:
        """Hook: a new plugin replaced the old one while configured."""

    def plugin_for_request(self, name: str) -> tuple[str, Plugin]:
        """(name, plugin) a request asks for: the component's own plugin for an empty name or
        its own; else that plugin of the component's group, loaded once with its default
        parameters and kept until the component's plugin is switched or it is cleaned up."""
        own = self.require_plugin()
        if not name or name == self.state.plugin:
            return self.state.plugin, own
        if name not in self._request_plugins:
            try:
                cls, _ = load_plugin_class(self.state.plugin_group, name, self.PLUGIN_INTERFACE)
            except PluginError as exc:
                installed = ", ".join(discover(self.state.plugin_group))
                raise PluginError(exc.message, code=exc.code, hint=f"installed: {installed}") from exc
            plugin = cls()
            plugin.configure(PluginContext(
                component=self.COMPONENT,
                parameters={s.name: s.default for s in cls.parameters} | {s.name: self.param(s.name)
                                                                          for s in self.PARAMETERS},
                state_dir=state_dir(), logger=_plugin_logger(self, name)))
            plugin.activate()
            self._request_plugins[name] = plugin
        return name, self._request_plugins[name]

    def _drop_request_plugins(self) -> None:
        plugins, self._request_plugins = self._request_plugins, {}
        for plugin in plugins.values():
            try:
                plugin.shutdown()
            except Exception:  # a plugin's bug must not stop the component
                self.get_logger().error(f"plugin shutdown failed:\n{traceback.format_exc()}")

    def require_plugin(self) -> Plugin:
        """The loaded plugin; raises NotReadyError with a hint if there is none."""
        self.require_active()
        if self.plugin is None:
            error = self.state.last_error
            raise NotReadyError(
                f"{self.COMPONENT} has no working plugin: {error.message or 'none loaded'}",
                hint=error.hint or f"set {self.COMPONENT}'s `plugin` parameter to one of: "
                                   f"{', '.join(self.state.available_plugins) or 'none installed'}")
        return self.plugin

    # ------------------------------------------------------------------ lifecycle
    @property
    def lifecycle_state(self) -> tuple[int, str]:
        return tuple(self._state_machine.current_state)

    @property
    def is_active(self) -> bool:
        return self.lifecycle_state[1] == "active"

    def require_active(self) -> None:
        label = self.lifecycle_state[1]
        if label != "active":
            raise NotReadyError(
                f"{self.COMPONENT} is {label}, not active",
                hint=f"bring it up with './sarathi lifecycle {self.COMPONENT} "
                     f"{'configure' if label == 'unconfigured' else 'activate'}' "
                     "(or start the system with './sarathi up')")

    def _transition(self, name: str, body: Callable[[], None]) -> TransitionCallbackReturn:
        """Run a transition's work; report failures; publish the state it will end in."""
        after_success, after_failure = _ENDS_IN[name]
        try:
            body()
        except SarathiError as exc:
            self.state.fail(exc)
            self.emit(Event.ERROR, f"{name}_failed", exc.code, exc.message, exc.hint)
            self.publish_status(after_failure)
            return TransitionCallbackReturn.FAILURE
        except Exception as exc:
            self.get_logger().error(f"{name} raised:\n{traceback.format_exc()}")
            self.state.fail(SarathiError(f"{name} raised {type(exc).__name__}: {exc}",
                                         hint="this is a bug; the component's log has the traceback"))
            self.publish_status(_UNCONFIGURED)
            return TransitionCallbackReturn.ERROR
        self.publish_status(after_success)
        return _TRANSITION_OK

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        def body() -> None:
            self.state.clear_error()
            if self.PLUGIN_INTERFACE is not None:
                self._load_plugin(self.plugin_name)
            self.on_configure_component()
            self.state.activity, self.state.detail = Activity.INACTIVE, "configured"
        return self._transition("configure", body)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        def body() -> None:
            if self.plugin is not None:
                self.plugin.activate()
            self.on_activate_component()
            self.state.activity, self.state.detail = Activity.IDLE, ""
        result = self._transition("activate", body)
        if result == _TRANSITION_OK:
            super().on_activate(state)
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        def body() -> None:
            self.on_deactivate_component()
            if self.plugin is not None:
                self.plugin.deactivate()
            self.state.activity, self.state.detail = Activity.INACTIVE, "deactivated"
        result = self._transition("deactivate", body)
        if result == _TRANSITION_OK:
            super().on_deactivate(state)
        return result

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        def body() -> None:
            self._unload_plugin()          # first: a plugin's threads may still use what cleanup frees
            self.on_cleanup_component()
            self.state.activity, self.state.detail = Activity.INACTIVE, "unconfigured"
        return self._transition("cleanup", body)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        return self._transition("shutdown", self.release)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.release()
        return _TRANSITION_OK

    def fast_subscription(self, msg_type: Any, topic: str, callback: Callable[[Any], None], qos: Any = 50) -> Any:
        """A high-rate subscription (e.g. /joint_states at 250 Hz) on the component's side node
        ``<component>/input`` with a single-threaded executor of its own (see sarathi_core.ros.fast_input):
        its callbacks run one at a time and must not block; SCHED_FIFO at `INPUT_PRIORITY` if above 0."""
        from sarathi_core.ros.fast_input import FastInput

        if self._fast_input is None:
            self._fast_input = FastInput(self.context, f"{NAMESPACE}/{self.COMPONENT}", "input", self.get_logger(),
                                         self.INPUT_PRIORITY)
        return self._fast_input.subscribe(msg_type, topic, callback, qos)

    def destroy_node(self) -> None:
        if self._fast_input is not None:
            self._fast_input.close()
            self._fast_input = None
        super().destroy_node()

    def release(self) -> None:
        """Free everything the component holds, from any state (idempotent)."""
        self._unload_plugin()
        try:
            self.on_cleanup_component()
        except Exception:
            self.get_logger().error(f"cleanup raised:\n{traceback.format_exc()}")
        self.state.activity = Activity.INACTIVE if self.state.activity != Activity.ERROR \
            else Activity.ERROR

    # Hooks for subclasses: create in configure, release in cleanup (lifecycle_py discipline).
    def on_configure_component(self) -> None: ...
    def on_activate_component(self) -> None: ...
    def on_deactivate_component(self) -> None: ...
    def on_cleanup_component(self) -> None: ...

    # ------------------------------------------------------------------ interface
    def action_server(self, action_type: Any, name: str,
                      execute: Callable[[Any], Any]) -> Any:
        """An action server whose goals are always accepted and answered.

        `execute(goal_handle)` returns the result message. A goal that arrives while
        the component is not active, or whose execution raises, is aborted with the
        error code, message and hint in ``result.error_code``, so a client always
        learns why (a plain goal rejection carries no reason in ROS 2). A goal that fails
        or is cancelled is also an event (``goal_failed``, WARN; ``goal_cancelled``, INFO)
        with the same code, message and hint, so the event log tells what happened.
        """
        from rclpy.action import ActionServer, CancelResponse
        from rclpy.callback_groups import ReentrantCallbackGroup

        from sarathi_core.ros.introspection import ActionIntrospection

        requests = ActionIntrospection(self, action_type, name)   # goals and results, for recordings

        def run(goal_handle: Any) -> Any:
            requests.goal_received(goal_handle)
            result = serve(goal_handle)
            requests.result_sent(goal_handle, result)
            self._report_goal_end(name, goal_handle, result.error_code)
            return result

        def cancel(goal_handle: Any) -> CancelResponse:
            requests.cancel_requested(goal_handle)
            return CancelResponse.ACCEPT

        def serve(goal_handle: Any) -> Any:
            try:
                self.require_active()
                result = execute(goal_handle)
                if goal_handle.is_active and not goal_handle.is_cancel_requested:
                    if result.error_code.val in (0, ErrorCode.SUCCESS):
                        result.error_code = error_msg()
                        goal_handle.succeed()
                    else:
                        goal_handle.abort()
                elif goal_handle.is_cancel_requested and goal_handle.is_active:
                    goal_handle.canceled()
                return result
            except Exception as exc:
                if not isinstance(exc, SarathiError):
                    self.get_logger().error(f"{name} raised:\n{traceback.format_exc()}")
                result = action_type.Result()
                result.error_code = error_from_exception(exc)
                if goal_handle.is_cancel_requested and result.error_code.val == ErrorCode.CANCELLED:
                    goal_handle.canceled()
                elif goal_handle.is_active:
                    goal_handle.abort()
                return result

        return ActionServer(self, action_type, name, run, cancel_callback=cancel,
                            callback_group=ReentrantCallbackGroup())

    def _report_goal_end(self, action: str, goal_handle: Any, error: Any) -> None:
        """An event for a goal of `action` that did not succeed (`error`: its result's ErrorCode)."""
        if error.val in (0, ErrorCode.SUCCESS):
            return
        try:
            code = ErrorCode(error.val)
        except ValueError:              # a plugin's own number: still reported
            code = ErrorCode.FAILURE
        data = {"action": action, "goal": goal_handle.goal_id.uuid.tobytes().hex()[:8]}
        if code == ErrorCode.CANCELLED:
            self.emit(Event.INFO, "goal_cancelled", code, error.message, error.hint, data)
        else:
            self.emit(Event.WARN, "goal_failed", code, error.message, error.hint, data)

    def create_service(self, srv_type: Any, srv_name: str, callback: Callable[[Any, Any], Any],
                       **kwargs: Any) -> Any:
        """`rclpy.node.Node.create_service`; the calls of a service that changes what the framework
        does (`introspection.RECORDED_SERVICES`) are also published on ``<service>/_service_event``."""
        from sarathi_core.ros.introspection import introspect_service

        service = super().create_service(srv_type, srv_name, callback, **kwargs)
        introspect_service(self, service)
        return service

    # -------------------------------------------------------------- status/events
    @contextlib.contextmanager
    def busy(self, detail: str, goal_id: str = "") -> Iterator[None]:
        """Mark the component busy while the block runs."""
        self.state.activity, self.state.detail, self.state.active_goal_id = Activity.BUSY, detail, goal_id
        self.publish_status()
        try:
            yield
        finally:
            self.state.activity = Activity.IDLE if self.is_active else Activity.INACTIVE
            self.state.detail, self.state.active_goal_id = "", ""
            self.publish_status()

    def status(self, lifecycle: tuple[int, str] | None = None) -> ComponentStatus:
        return status_msg(self.state, self.get_fully_qualified_name(), lifecycle or self.lifecycle_state,
                          self.get_clock().now().to_msg())

    def publish_status(self, lifecycle: tuple[int, str] | None = None) -> None:
        """Publish status; `lifecycle` overrides the state during a transition (its end state)."""
        status = self.status(lifecycle)
        self._status_pub.publish(status)
        array = DiagnosticArray()
        array.header.stamp = status.stamp
        array.status = [diagnostic_status(status)]
        self._diagnostics_pub.publish(array)

    def emit(self, severity: int, kind: str, code: ErrorCode = ErrorCode.SUCCESS,
             message: str = "", hint: str = "", data: Mapping[str, str] | None = None) -> Event:
        """Publish an event on /sarathi/events and log it."""
        event = Event(source=self.get_fully_qualified_name(), severity=severity, type=kind,
                      error=error_msg(code, message, hint),
                      data=[KeyValue(key=k, value=str(v)) for k, v in (data or {}).items()])
        event.header.stamp = self.get_clock().now().to_msg()
        self._events.append(event)
        self._events_pub.publish(event)
        text = f"[{kind}] {message}" + (f" (hint: {hint})" if hint else "")
        log = self.get_logger()   # rclpy fixes a call site's severity: one call per level
        if severity <= Event.DEBUG:
            log.debug(text)
        elif severity == Event.INFO:
            log.info(text)
        elif severity == Event.WARN:
            log.warning(text)
        else:
            log.error(text)
        return event

    def _on_get_status(self, request: GetStatus.Request, response: GetStatus.Response) -> GetStatus.Response:
        response.error_code = error_msg()
        response.components = [self.status()]
        if request.max_events:
            response.events = list(self._events)[-request.max_events:]
        return response

    def _on_forget_settings(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self._settings.forget()
        response.success = True
        response.message = (f"forgot the remembered settings of {self.COMPONENT} "
                            f"({self._settings.path}); values stay until the next start")
        return response


def _plugin_logger(node: Component, plugin: str):
    import logging

    logger = logging.getLogger(f"sarathi.{node.COMPONENT}.{plugin}")
    if not any(isinstance(h, _RosLogHandler) for h in logger.handlers):
        logger.addHandler(_RosLogHandler(node))
        logger.setLevel(logging.DEBUG)
        logger.propagate = False
    return logger


class _RosLogHandler:
    """Forwards a plugin's Python logging to the node's ROS logger."""

    level = 0

    def __init__(self, node: Component) -> None:
        self._node = node

    def handle(self, record) -> None:  # logging.Handler protocol, minimal
        log = self._node.get_logger()
        message = record.getMessage()
        if record.levelno >= 40:
            log.error(message)
        elif record.levelno >= 30:
            log.warning(message)
        elif record.levelno >= 20:
            log.info(message)
        else:
            log.debug(message)


def service_handler(method: Callable) -> Callable:
    """Wrap a service callback: a raised error fills ``response.error_code``.

    SarathiError becomes its code, message and hint; anything else is reported as
    an internal error with the traceback in the log. The component keeps running.
    """

    @functools.wraps(method)
    def wrapper(self: Component, request: Any, response: Any) -> Any:
        try:
            result = method(self, request, response)
            if result is None:
                result = response
            if hasattr(result, "error_code") and result.error_code.val == 0:
                result.error_code = error_msg()
            return result
        except Exception as exc:  # report, never crash the component
            if not isinstance(exc, SarathiError):
                self.get_logger().error(f"{method.__name__} raised:\n{traceback.format_exc()}")
            response.error_code = error_from_exception(exc)
            return response

    return wrapper
