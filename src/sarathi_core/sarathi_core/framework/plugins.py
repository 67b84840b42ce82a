"""Plugin interfaces and their discovery through Python entry points.

A plugin is a class registered by any installed distribution under an
entry-point group (``sarathi.planners``, ``sarathi.robots``, ...). Each group has
one interface, an `abc.ABC` subclass of `Plugin` that states the group and its
`INTERFACE_VERSION`. A plugin says which interface version it implements with
`interface_version`; a mismatch is refused at load time, as colcon-core does with
its extension points.

Discovery re-reads the installed distributions on every call, so a distribution
installed into a directory on ``sys.path`` after start is found on the next load.
"""

from __future__ import annotations

import abc
import dataclasses
import importlib
import importlib.metadata
import logging
import pathlib
import traceback
from collections.abc import Mapping
from typing import Any, ClassVar

from sarathi_core.framework.errors import ErrorCode, PluginError
from sarathi_core.framework.parameters import ParameterSpec

logger = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class PluginContext:
    """What a component hands its plugin when configuring it.

    Attributes:
        component: node name of the owning component, e.g. ``path_planner``.
        parameters: current values of the component's and the plugin's parameters
            (plugin parameters without their ``<plugin>.`` prefix).
        state_dir: a directory the plugin may write to (settings, caches).
        logger: where the plugin logs.
    """

    component: str
    parameters: Mapping[str, Any]
    state_dir: pathlib.Path
    logger: logging.Logger


class Plugin(abc.ABC):
    """Base of every plugin interface.

    Interfaces set `GROUP` and `INTERFACE_VERSION`; plugins set `interface_version`
    to the interface version they were written for, and may list their own tunables
    in `parameters` (declared by the component as ``<plugin name>.<parameter>``).
    """

    GROUP: ClassVar[str] = ""
    INTERFACE_VERSION: ClassVar[int] = 0

    interface_version: ClassVar[int | None] = None
    #: One line shown in the list of available plugins.
    summary: ClassVar[str] = ""
    parameters: ClassVar[tuple[ParameterSpec, ...]] = ()

    def configure(self, context: PluginContext) -> None:
        """Prepare for work; raise a `SarathiError` if the configuration is unusable."""
        self.context = context

    def activate(self) -> None:
        """Start doing work (the component became active)."""

    def deactivate(self) -> None:
        """Stop doing work; resources stay allocated."""

    def shutdown(self) -> None:
        """Release everything; the plugin is not used again."""

    def on_parameter_changed(self, name: str, value: Any) -> None:
        """A parameter of this plugin (name without prefix) changed at run time."""


@dataclasses.dataclass(frozen=True)
class PluginInfo:
    """One registered plugin, as its entry point describes it."""

    name: str
    group: str
    target: str  # "module:attribute"
    distribution: str
    version: str


def discover(group: str) -> dict[str, PluginInfo]:
    """Every plugin registered under `group`, by name, freshly read from disk."""
    importlib.invalidate_caches()
    found: dict[str, PluginInfo] = {}
    for entry_point in importlib.metadata.entry_points(group=group):
        dist = getattr(entry_point, "dist", None)
        found.setdefault(
            entry_point.name,
            PluginInfo(
                name=entry_point.name,
                group=group,
                target=entry_point.value,
                distribution=dist.metadata["Name"] if dist is not None else "?",
                version=dist.version if dist is not None else "?",
            ),
        )
    return dict(sorted(found.items()))


def _import_target(target: str) -> Any:
    module_name, _, attribute = target.partition(":")
    obj: Any = importlib.import_module(module_name)
    for part in filter(None, attribute.split(".")):
        obj = getattr(obj, part)
    return obj


def load_plugin_class(group: str, name: str, interface: type[Plugin]) -> tuple[type[Plugin], PluginInfo]:
    """Find, import and check the plugin `name` of `group`.

    Raises:
        PluginError: UNKNOWN_PLUGIN if nothing of that name is registered,
            PLUGIN_LOAD_FAILED if it does not import, is not a subclass of
            `interface`, or implements another interface version.
    """
    available = discover(group)
    info = available.get(name)
    if info is None:
        names = ", ".join(available) or "none"
        raise PluginError(
            f"no plugin '{name}' is installed in group '{group}'; available: {names}",
            hint=f"set the `plugin` parameter to one of: {names}; or install a distribution "
            f"that registers '{name}' under the entry-point group '{group}'",
            code=ErrorCode.UNKNOWN_PLUGIN,
        )
    others = ", ".join(n for n in available if n != name) or "none"
    try:
        cls = _import_target(info.target)
    except Exception as exc:  # a broken plugin must not take the component down
        logger.error("plugin %s (%s) failed to import:\n%s", name, info.target, traceback.format_exc())
        raise PluginError(
            f"plugin '{name}' ({info.target}, from {info.distribution} {info.version}) failed to "
            f"import: {type(exc).__name__}: {exc}",
            hint=f"fix or reinstall {info.distribution}, or choose another plugin: {others}",
        ) from exc
    if not (isinstance(cls, type) and issubclass(cls, interface)):
        raise PluginError(
            f"plugin '{name}' ({info.target}) is not a {interface.__name__}",
            hint=f"its class must derive from {interface.__module__}.{interface.__name__}; other plugins: {others}",
        )
    if cls.interface_version != interface.INTERFACE_VERSION:
        raise PluginError(
            f"plugin '{name}' implements {interface.__name__} version {cls.interface_version}, "
            f"but this Sarathi provides version {interface.INTERFACE_VERSION}",
            hint=f"update {info.distribution} for interface version {interface.INTERFACE_VERSION} "
            f"(set `interface_version = {interface.INTERFACE_VERSION}` once it is ported), "
            f"or choose another plugin: {others}",
        )
    if getattr(cls, "__abstractmethods__", None):
        missing = ", ".join(sorted(cls.__abstractmethods__))
        raise PluginError(
            f"plugin '{name}' ({info.target}) does not implement: {missing}",
            hint=f"implement those methods of {interface.__name__}, or choose another plugin: {others}",
        )
    return cls, info


def configured_plugin(interface: type[Plugin], name: str, component: str, **parameters: Any) -> Plugin:
    """The plugin `name` of `interface`'s group, configured outside any component with its
    parameters' defaults updated by `parameters` (for tools and benches that need no ROS graph).

    Raises:
        PluginError: as `load_plugin_class`; SarathiError: the plugin's refusal of its configuration.
    """
    cls, _ = load_plugin_class(interface.GROUP, name, interface)
    plugin = cls()
    values = {spec.name: spec.default for spec in cls.parameters} | parameters
    plugin.configure(PluginContext(component, values, pathlib.Path("."), logger))
    return plugin


def registered_class(group: str, name: str) -> type | None:
    """The class registered as `name` in `group`, imported but not checked against an interface
    (to read what a plugin declares, e.g. a controller's INPUT); None if none is or it does not import."""
    info = discover(group).get(name)
    if info is None:
        return None
    try:
        cls = _import_target(info.target)
    except Exception:  # load_plugin_class reports why, where the plugin is used
        return None
    return cls if isinstance(cls, type) else None


def check_group(group: str, interface: type[Plugin]) -> tuple[list[str], dict[str, str]]:
    """Names of the plugins of `group` that load, and the reason each other one does not."""
    working: list[str] = []
    broken: dict[str, str] = {}
    for name in discover(group):
        try:
            load_plugin_class(group, name, interface)
        except PluginError as exc:
            broken[name] = exc.message
        else:
            working.append(name)
    return working, broken
