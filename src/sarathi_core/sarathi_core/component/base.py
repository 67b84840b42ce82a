"""The base lifecycle node of every Sarathi component, and its lifecycle.

A component is an rclpy lifecycle node under ``/sarathi`` that

- loads its algorithm as a plugin named by the ``plugin`` parameter, from the
  entry-point group of its interface; switching the parameter on an idle
  component reloads the plugin in the running process (`plugin_host`);
- declares its tunables from `ParameterSpec` lists (its own, and its plugin's as
  ``<plugin>.<name>``), checks every new value and remembers run-time changes in
  its settings file, applied again on the next start (`parameters`);
- reports its `ComponentStatus` on ``~/get_status``, ``/sarathi/component_status``
  and ``/diagnostics``, and its events on ``/sarathi/events`` (`status`);
- publishes the requests it receives — action goals, cancels and results, and calls of
  the services in `introspection.RECORDED_SERVICES` — as service events
  (``.../_service_event``), so that a recording holds them (`interface`).

This module holds the class, its construction and its lifecycle transitions.
Subclasses set the class attributes and fill in the ``on_*_component`` hooks and
their public interface; they keep algorithms out of the node (see STYLE.md).
"""

from __future__ import annotations

import collections
import traceback
from collections.abc import Callable
from typing import Any, ClassVar

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from std_srvs.srv import Trigger

from sarathi_core.component.interface import InterfaceMixin
from sarathi_core.component.parameters import ParametersMixin
from sarathi_core.component.plugin_host import PluginHostMixin
from sarathi_core.component.status import StatusMixin
from sarathi_core.component.topics import EVENTS_TOPIC, NAMESPACE, STATUS_TOPIC
from sarathi_core.framework.errors import ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import Plugin, discover
from sarathi_core.framework.settings import SettingsStore
from sarathi_core.framework.status import Activity, ComponentState
from sarathi_core.ros.qos import EVENTS_QOS, STATUS_QOS
from sarathi_msgs.msg import ComponentStatus, Event
from sarathi_msgs.srv import GetStatus

_TRANSITION_OK = TransitionCallbackReturn.SUCCESS
_UNCONFIGURED, _INACTIVE, _ACTIVE, _FINALIZED = (1, "unconfigured"), (2, "inactive"), (3, "active"), (4, "finalized")
#: transition -> (state after success, state after failure), lifecycle_msgs/State ids and labels
_ENDS_IN = {
    "configure": (_INACTIVE, _UNCONFIGURED),
    "activate": (_ACTIVE, _INACTIVE),
    "deactivate": (_INACTIVE, _ACTIVE),
    "cleanup": (_UNCONFIGURED, _INACTIVE),
    "shutdown": (_FINALIZED, _FINALIZED),
}


class Component(ParametersMixin, PluginHostMixin, StatusMixin, InterfaceMixin, LifecycleNode):
    """Base class of the framework's component nodes.

    Class attributes:
        COMPONENT: node name, e.g. ``path_planner``.
        PLUGIN_INTERFACE: the `Plugin` interface its plugins implement, or None.
        DEFAULT_PLUGIN: plugin loaded when neither config nor settings name one.
        PARAMETERS: the component's own tunables.
        INPUT_PRIORITY: SCHED_FIFO priority of the `fast_subscription` thread (0: normal scheduling).

    Its parts live beside this module: `ParametersMixin` (parameters), `PluginHostMixin`
    (plugin_host), `StatusMixin` (status) and `InterfaceMixin` (interface).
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
        self._request_plugins: dict[str, Plugin] = {}  # other plugins named by requests
        self._fast_input = None  # side node for high-rate subscriptions
        self._plugin_specs: dict[str, ParameterSpec] = {}  # full name -> spec
        self._specs: dict[str, ParameterSpec] = {s.name: s for s in self.parameter_specs()}
        self._events: collections.deque[Event] = collections.deque(maxlen=100)
        self._quiet_parameters = False  # applying remembered settings: do not re-persist
        self._declaring = False
        self._settings = SettingsStore.for_component(self.COMPONENT)

        self._events_pub = self.create_publisher(Event, EVENTS_TOPIC, EVENTS_QOS)
        self._status_pub = self.create_publisher(ComponentStatus, STATUS_TOPIC, STATUS_QOS)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_service(GetStatus, "~/get_status", self._on_get_status)
        self.create_service(Trigger, "~/forget_settings", self._on_forget_settings)

        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._parameters_changed)
        self._declaring = True  # declarations are not changes: no hooks, nothing remembered
        try:
            for spec in self._specs.values():
                self._declare(spec.name, spec)
            self._apply_remembered(self._specs)
        finally:
            self._declaring = False
        self._warn_unknown_overrides()
        if self._settings.load_error:
            self.emit(
                Event.WARN,
                "settings_damaged",
                ErrorCode.INVALID_PARAMETER,
                self._settings.load_error,
                "the component started with defaults",
            )
        self.state.plugin = self.plugin_name
        self.state.available_plugins = list(discover(group)) if group else []
        self._status_timer = self.create_timer(self.STATUS_PERIOD_S, self.publish_status)
        self.publish_status()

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
                "(or start the system with './sarathi up')",
            )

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
            self.state.fail(
                SarathiError(
                    f"{name} raised {type(exc).__name__}: {exc}",
                    hint="this is a bug; the component's log has the traceback",
                )
            )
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
            self._unload_plugin()  # first: a plugin's threads may still use what cleanup frees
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
            self._fast_input = FastInput(
                self.context, f"{NAMESPACE}/{self.COMPONENT}", "input", self.get_logger(), self.INPUT_PRIORITY
            )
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
        self.state.activity = Activity.INACTIVE if self.state.activity != Activity.ERROR else Activity.ERROR

    # Hooks for subclasses: create in configure, release in cleanup (lifecycle_py discipline).
    def on_configure_component(self) -> None: ...
    def on_activate_component(self) -> None: ...
    def on_deactivate_component(self) -> None: ...
    def on_cleanup_component(self) -> None: ...
