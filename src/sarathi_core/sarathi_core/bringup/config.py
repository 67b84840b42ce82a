"""System configs: which components run, with which plugin and parameters.

A config is a YAML file::

    name: sim                      # shown in status output
    compose: false                 # true: every component in one process
    startup_timeout_s: 20          # per component, to come up
    max_restarts: 3                # a component process that dies is started again this often
    processes:                     # helpers that are not components (e.g. the simulator)
      simulator:
        command: [python, -m, sarathi_sim.node]
        ready_after_s: 0.5
    components:
      robot:
        plugin: kuka_kr5_sdh
        parameters: {host_name: 127.0.0.1}
      path_planner:                # null or {} keeps every default
      motion_controller:
        after: [robot]             # bring up after these (default: the framework's table)
    host:                          # optional: this host of a system split across hosts
      name: cell                   #   (see sarathi_core.bringup.hosts)
      address: 10.77.0.1
      peers: {server: 10.77.0.2}

A component that is not listed does not run (thesis 4.1.1-1). The parsing here is
pure Python; `known_components` is the list of registered component names.
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Iterable, Mapping
from typing import Any

import yaml

from sarathi_core.bringup.hosts import HostConfig, parse_host
from sarathi_core.framework.errors import ConfigError

#: Which components a component works with, so they are brought up first.
DEFAULT_AFTER: Mapping[str, tuple[str, ...]] = {
    "event_processor": (),
    "reporter": ("event_processor",),
    "robot": ("event_processor",),
    "estimator": ("robot",),
    "parameter_estimator": ("robot", "estimator"),
    "path_planner": ("robot",),
    "trajectory_generator": ("robot",),
    "interpolator": ("trajectory_generator",),
    "motion_controller": ("robot", "estimator", "interpolator"),
    "sequencer": ("motion_controller", "estimator"),
    "free_motion": ("robot", "motion_controller"),
    "command_processor": ("path_planner", "trajectory_generator", "motion_controller", "sequencer"),
}

_TOP_KEYS = {"name", "compose", "startup_timeout_s", "max_restarts", "processes", "components", "host"}
_COMPONENT_KEYS = {"plugin", "parameters", "after"}
_PROCESS_KEYS = {"command", "ready_after_s", "env"}


@dataclasses.dataclass(frozen=True)
class ComponentConfig:
    name: str
    plugin: str | None  # None: the component's default
    parameters: Mapping[str, Any]
    after: tuple[str, ...]


@dataclasses.dataclass(frozen=True)
class ProcessConfig:
    name: str
    command: tuple[str, ...]
    ready_after_s: float
    env: Mapping[str, str]


@dataclasses.dataclass(frozen=True)
class SystemConfig:
    name: str
    compose: bool
    startup_timeout_s: float
    components: tuple[ComponentConfig, ...]  # in bring-up order
    processes: tuple[ProcessConfig, ...]
    source: str
    max_restarts: int = 3
    host: HostConfig | None = None  # None: every component of the system on this host

    def component(self, name: str) -> ComponentConfig | None:
        return next((c for c in self.components if c.name == name), None)


def load_config(path: str | pathlib.Path, known_components: Iterable[str]) -> SystemConfig:
    """Read and check a system config file.

    Raises:
        ConfigError: with the file, the place and a hint, for anything unusable.
    """
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(
            f"cannot read the config file {path}: {exc.strerror}",
            hint="give the path of an existing config file; examples are in config/",
        ) from exc
    return parse_config(text, known_components, source=str(path))


def parse_config(text: str, known_components: Iterable[str], source: str = "<config>") -> SystemConfig:
    """Parse config text; see the module docstring for the format."""
    known = sorted(known_components)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(
            f"{source} is not valid YAML{where}: {problem}",
            hint="check the indentation and the ':' after each key there",
        ) from exc
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: the top level must be a mapping, found {type(data).__name__}",
            hint="start the file with keys like 'name:' and 'components:'",
        )
    _no_unknown_keys(data, _TOP_KEYS, source, "the top level")
    components_raw = data.get("components") or {}
    if not isinstance(components_raw, dict) or not components_raw:
        raise ConfigError(
            f"{source}: 'components' must map component names to their settings",
            hint=f"list at least one of: {', '.join(known)}",
        )
    components: dict[str, ComponentConfig] = {}
    for name, entry in components_raw.items():
        name = str(name)
        if name not in known:
            raise ConfigError(f"{source}: unknown component '{name}'", hint=f"components are: {', '.join(known)}")
        components[name] = _component(name, entry or {}, source)
    for component in components.values():
        for dep in component.after:
            if dep not in known:
                raise ConfigError(
                    f"{source}: components.{component.name}.after names an unknown component '{dep}'",
                    hint=f"components are: {', '.join(known)}",
                )
    processes = tuple(_process(str(n), e or {}, source) for n, e in (data.get("processes") or {}).items())
    timeout = data.get("startup_timeout_s", 20.0)
    if not isinstance(timeout, (int, float)) or isinstance(timeout, bool) or timeout <= 0:
        raise ConfigError(
            f"{source}: startup_timeout_s must be a positive number of seconds",
            hint="for example: startup_timeout_s: 20",
        )
    compose = data.get("compose", False)
    if not isinstance(compose, bool):
        raise ConfigError(f"{source}: compose must be true or false", hint="compose: false")
    restarts = data.get("max_restarts", 3)
    if not isinstance(restarts, int) or isinstance(restarts, bool) or restarts < 0:
        raise ConfigError(
            f"{source}: max_restarts must be a whole number >= 0",
            hint="for example: max_restarts: 3 (0: a component that dies stays down)",
        )
    host = parse_host(data["host"], source) if data.get("host") is not None else None
    return SystemConfig(
        name=str(data.get("name") or pathlib.Path(source).stem),
        compose=compose,
        startup_timeout_s=float(timeout),
        components=tuple(components[n] for n in bringup_order(components)),
        processes=processes,
        source=source,
        max_restarts=restarts,
        host=host,
    )


def bringup_order(components: Mapping[str, ComponentConfig]) -> list[str]:
    """Component names so that each comes after those it depends on (stable, cycle-checked)."""
    order: list[str] = []
    state: dict[str, int] = {}  # 1 = visiting, 2 = done

    def visit(name: str, chain: tuple[str, ...]) -> None:
        if state.get(name) == 2:
            return
        if state.get(name) == 1:
            cycle = " -> ".join(chain + (name,))
            raise ConfigError(
                f"components depend on each other in a cycle: {cycle}", hint="remove one of these from an 'after:' list"
            )
        state[name] = 1
        for dep in components[name].after:
            if dep in components:
                visit(dep, chain + (name,))
        state[name] = 2
        order.append(name)

    for name in components:
        visit(name, ())
    return order


def _component(name: str, entry: Any, source: str) -> ComponentConfig:
    where = f"components.{name}"
    if not isinstance(entry, dict):
        raise ConfigError(
            f"{source}: {where} must be a mapping (plugin, parameters, after)",
            hint=f"write '{name}: {{plugin: NAME}}' or leave it empty for defaults",
        )
    _no_unknown_keys(entry, _COMPONENT_KEYS, source, where)
    plugin = entry.get("plugin")
    if plugin is not None and (not isinstance(plugin, str) or not plugin):
        raise ConfigError(
            f"{source}: {where}.plugin must be a plugin name", hint="run './sarathi plugins' to list installed plugins"
        )
    parameters = entry.get("parameters") or {}
    if not isinstance(parameters, dict):
        raise ConfigError(
            f"{source}: {where}.parameters must map names to values",
            hint="for example: parameters: {position_tolerance: 0.01}",
        )
    for key, value in parameters.items():
        if not _is_parameter_value(value):
            raise ConfigError(
                f"{source}: {where}.parameters.{key} has an unsupported value {value!r}",
                hint="parameter values are booleans, numbers, strings or lists of one of those",
            )
    after = entry.get("after", DEFAULT_AFTER.get(name, ()))
    if not isinstance(after, (list, tuple)) or not all(isinstance(a, str) for a in after):
        raise ConfigError(
            f"{source}: {where}.after must be a list of component names", hint="for example: after: [robot]"
        )
    return ComponentConfig(name, plugin, dict(parameters), tuple(after))


def _process(name: str, entry: Any, source: str) -> ProcessConfig:
    where = f"processes.{name}"
    if not isinstance(entry, dict):
        raise ConfigError(
            f"{source}: {where} must be a mapping with a 'command' list",
            hint="for example: command: [python, -m, sarathi_sim.node]",
        )
    _no_unknown_keys(entry, _PROCESS_KEYS, source, where)
    command = entry.get("command")
    if isinstance(command, str):
        command = command.split()
    if not command or not all(isinstance(c, (str, int, float)) for c in command):
        raise ConfigError(
            f"{source}: {where}.command must be a non-empty list of words",
            hint="for example: command: [python, -m, sarathi_sim.node]",
        )
    env = entry.get("env") or {}
    if not isinstance(env, dict):
        raise ConfigError(f"{source}: {where}.env must map variable names to values", hint="env: {FOO: bar}")
    return ProcessConfig(
        name,
        tuple(str(c) for c in command),
        float(entry.get("ready_after_s", 0.0)),
        {str(k): str(v) for k, v in env.items()},
    )


def _no_unknown_keys(entry: Mapping[str, Any], allowed: set[str], source: str, where: str) -> None:
    unknown = sorted(set(map(str, entry)) - allowed)
    if unknown:
        raise ConfigError(
            f"{source}: unknown key(s) {', '.join(unknown)} in {where}",
            hint=f"allowed there: {', '.join(sorted(allowed))}",
        )


def _is_parameter_value(value: Any) -> bool:
    if isinstance(value, (bool, int, float, str)):
        return True
    if isinstance(value, list):
        kinds = {type(v) for v in value}
        return all(isinstance(v, (bool, int, float, str)) for v in value) and len(kinds) <= 1 or kinds <= {int, float}
    return False


def check_parameters(config: SystemConfig, specs_of: Mapping[str, Mapping[str, Any]]) -> SystemConfig:
    """Check every configured parameter against the components' specs; coerce ints to floats.

    `specs_of` maps a component name to its ParameterSpecs by name, including
    ``plugin`` and every ``<plugin>.<name>`` of its installed plugins.

    Raises:
        ConfigError: for an unknown parameter name or a refused value, with the place and a hint.
    """
    checked = []
    for component in config.components:
        specs = specs_of.get(component.name, {})
        parameters = {}
        for name, value in component.parameters.items():
            spec = specs.get(name)
            where = f"{config.source}: components.{component.name}.parameters.{name}"
            if spec is None:
                own = sorted(n for n in specs if "." not in n)
                raise ConfigError(
                    f"{where}: {component.name} has no parameter '{name}'",
                    hint=f"its parameters: {', '.join(own)}; a plugin's are '<plugin>.<name>' "
                    f"(see './sarathi param list {component.name}' on a running system)",
                )
            value = spec.coerce(value)
            reason = spec.check(value)
            if reason is not None:
                raise ConfigError(
                    f"{where}: {reason}", hint=spec.description + (f" Allowed: {spec.allowed}." if spec.allowed else "")
                )
            parameters[name] = value
        checked.append(dataclasses.replace(component, parameters=parameters))
    return dataclasses.replace(config, components=tuple(checked))
