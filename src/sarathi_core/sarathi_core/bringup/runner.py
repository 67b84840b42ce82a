"""Run one or more components in this process.

    python -m sarathi_core.bringup.runner robot [path_planner ...] [--ros-args ...]

Component classes are found through the ``sarathi.components`` entry-point group,
so a package can add a component the same way it adds a plugin.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from sarathi_core.framework.errors import ConfigError
from sarathi_core.framework.plugins import discover

COMPONENT_GROUP = "sarathi.components"


def component_classes() -> dict[str, str]:
    """Registered component names -> "module:Class" targets."""
    return {name: info.target for name, info in discover(COMPONENT_GROUP).items()}


def load_component(name: str) -> type:
    import importlib

    targets = component_classes()
    if name not in targets:
        raise ConfigError(f"unknown component '{name}'", hint=f"components are: {', '.join(targets)}")
    module_name, _, attribute = targets[name].partition(":")
    return getattr(importlib.import_module(module_name), attribute)


def parameter_specs(name: str) -> dict:
    """Every parameter spec a component can have: its own, and ``<plugin>.<name>`` of each plugin."""
    from sarathi_core.framework.errors import PluginError
    from sarathi_core.framework.plugins import load_plugin_class

    cls = load_component(name)
    specs = {spec.name: spec for spec in cls.parameter_specs()}
    interface = cls.PLUGIN_INTERFACE
    if interface is not None:
        for plugin in discover(interface.GROUP):
            try:
                plugin_cls, _ = load_plugin_class(interface.GROUP, plugin, interface)
            except PluginError:
                continue
            specs.update({f"{plugin}.{spec.name}": spec for spec in plugin_cls.parameters})
    return specs


def run(classes: Sequence[type], args: Sequence[str] | None = None) -> int:
    """Create the components, spin them until Ctrl-C or SIGTERM, then release them."""
    rclpy.init(args=list(args) if args is not None else None)
    nodes = []
    executor = MultiThreadedExecutor(num_threads=max(4, 2 * len(classes)))
    try:
        for cls in classes:
            node = cls()
            nodes.append(node)
            executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in reversed(nodes):
            node.release()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if "--ros-args" in argv:
        index = argv.index("--ros-args")
        argv, ros_args = argv[:index], argv[index:]
    if not argv:
        print(
            f"usage: runner COMPONENT... [--ros-args ...]; components: {', '.join(component_classes())}",
            file=sys.stderr,
        )
        return 2
    try:
        classes = [load_component(name) for name in argv]
    except ConfigError as exc:
        print(f"error: {exc.message}\n  hint: {exc.hint}", file=sys.stderr)
        return 2
    return run(classes, [sys.argv[0], *ros_args])


if __name__ == "__main__":
    sys.exit(main())
