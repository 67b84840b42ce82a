"""The plugin host of a component: loads the plugin its ``plugin`` parameter names from its
interface's entry-point group, declares the plugin's parameters as ``<plugin>.<name>``,
switches plugins in the running process, and loads the other plugins a request may name."""

from __future__ import annotations

import traceback

from sarathi_core.component.status import plugin_logger
from sarathi_core.framework.errors import NotReadyError, PluginError, SarathiError
from sarathi_core.framework.plugins import Plugin, PluginContext, discover, load_plugin_class
from sarathi_core.framework.settings import state_dir
from sarathi_core.framework.status import Activity
from sarathi_msgs.msg import Event


class PluginHostMixin:
    """The plugin side of `Component` (mixed into it; uses its parameters, state and `emit`)."""

    @property
    def plugin_name(self) -> str:
        return self.get_parameter("plugin").value if self.PLUGIN_INTERFACE else ""

    def _check_plugin_switch(self, name: str) -> str | None:
        if self.state.activity == Activity.BUSY:
            return (
                f"{self.COMPONENT} is busy ({self.state.detail}); switch plugins when it is "
                "idle, or cancel the goal first"
            )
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
            logger=plugin_logger(self, name),
        )
        try:
            plugin.configure(context)
        except SarathiError:
            raise
        except Exception as exc:
            self.get_logger().error(f"plugin {name} failed to configure:\n{traceback.format_exc()}")
            raise PluginError(
                f"plugin '{name}' failed to configure: {type(exc).__name__}: {exc}",
                hint="see the component's log for the traceback",
            ) from exc
        self.plugin = plugin
        self.state.plugin, self.state.plugin_version = name, info.version
        self.state.plugin_loaded = True
        self.state.available_plugins = list(discover(self.state.plugin_group))
        self.emit(
            Event.INFO,
            "plugin_loaded",
            message=f"loaded plugin {name} {info.version}",
            data={"plugin": name, "distribution": info.distribution},
        )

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
            plugin.configure(
                PluginContext(
                    component=self.COMPONENT,
                    parameters={s.name: s.default for s in cls.parameters}
                    | {s.name: self.param(s.name) for s in self.PARAMETERS},
                    state_dir=state_dir(),
                    logger=plugin_logger(self, name),
                )
            )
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
                hint=error.hint
                or f"set {self.COMPONENT}'s `plugin` parameter to one of: "
                f"{', '.join(self.state.available_plugins) or 'none installed'}",
            )
        return self.plugin
