"""The ``sarathi`` command line: bring up, inspect and tune a running system.

Run through the entry script (``./sarathi COMMAND``), which sets up the
environment first. Exit codes: 0 success, 1 the operation failed, 2 bad usage.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import signal
import sys
import threading
import time
from collections.abc import Sequence

import yaml

from sarathi_core.framework.errors import SarathiError

USAGE_ERROR = 2


def _root() -> pathlib.Path:
    return pathlib.Path(os.environ.get("SARATHI_ROOT", pathlib.Path.cwd()))


def default_config() -> pathlib.Path:
    return _root() / "config" / "sim.yaml"


def fail(error: SarathiError | str, hint: str = "", code: int = 1) -> int:
    message, hint = (error.message, error.hint) if isinstance(error, SarathiError) else (error, hint)
    print(f"error: {message}", file=sys.stderr)
    if hint:
        print(f"  hint: {hint}", file=sys.stderr)
    return code


# ----------------------------------------------------------------------- output
def status_table(rows: list[dict[str, str]]) -> str:
    """A fixed-width table of component rows (keys: component, state, plugin, activity, note)."""
    columns = ("component", "state", "plugin", "activity", "note")
    widths = {c: max(len(c), *(len(r.get(c, "")) for r in rows)) for c in columns[:-1]}
    lines = ["  ".join(c.upper().ljust(widths.get(c, 0)) for c in columns).rstrip()]
    for row in rows:
        lines.append("  ".join(row.get(c, "").ljust(widths.get(c, 0)) for c in columns).rstrip())
    return "\n".join(lines)


def status_row(status) -> dict[str, str]:
    from sarathi_core.ros.messages import ACTIVITY_NAMES

    note = status.activity_detail
    if status.last_error.val not in (0, 1):
        note = status.last_error.message + (f" (hint: {status.last_error.hint})" if status.last_error.hint else "")
    return {"component": status.name, "state": status.lifecycle_state.label,
            "plugin": status.plugin or "-", "activity": ACTIVITY_NAMES.get(status.activity, "?"),
            "note": note}


# --------------------------------------------------------------------- commands
def collect_statuses(graph, only: str | None = None, names: list[str] | None = None,
                     settle_s: float = 1.0) -> list:
    """Latest status of every running component (or of `only`, or of the given `names`).

    The event processor's /sarathi/get_status knows every component that has
    published a status; components it has not seen are asked directly.
    """
    from sarathi_msgs.srv import GetStatus

    from sarathi_core.ros.graph import NAMESPACE, GraphError

    if only is not None:
        return [graph.status(graph.resolve(only))]
    statuses = {}
    if names is None and graph.wait_service(f"{NAMESPACE}/get_status", GetStatus, timeout_s=settle_s):
        try:
            response = graph.call(GetStatus, f"{NAMESPACE}/get_status", GetStatus.Request())
            statuses = {s.node: s for s in response.components}
        except GraphError:
            pass
    if names is not None:
        nodes = [f"{NAMESPACE}/{n}" for n in names]
    else:   # and what discovery finds that the event processor has not heard from yet
        nodes = graph.sarathi_nodes(settle_s=1.0)
    for node in nodes:
        if node not in statuses:
            try:
                statuses[node] = graph.status(node, timeout_s=3.0)
            except GraphError as exc:
                if names is not None:     # asked for by name: say what went wrong in its row
                    statuses[node] = _unreachable(node, exc)
                # else discovery listed a node that has just gone; it is not running
    return [statuses[k] for k in sorted(statuses)]


def _unreachable(node: str, exc: SarathiError):
    from sarathi_msgs.msg import ComponentStatus

    from sarathi_core.ros.messages import error_msg

    status = ComponentStatus(name=node.rsplit("/", 1)[-1], node=node, activity=ComponentStatus.ERROR)
    status.lifecycle_state.label = "?"
    status.last_error = error_msg(exc.code, exc.message, exc.hint)
    return status


def cmd_status(args: argparse.Namespace) -> int:
    from sarathi_core.ros.graph import GraphClient, GraphError

    with GraphClient() as graph:
        try:
            statuses = collect_statuses(graph, args.component, getattr(args, "names", None), args.wait)
        except GraphError as exc:
            return fail(exc)
    if not statuses:
        return fail("no Sarathi component is running",
                    "start one with './sarathi up' (or './sarathi demo')")
    print(status_table([status_row(s) for s in statuses]))
    return 0


def cmd_lifecycle(args: argparse.Namespace) -> int:
    from sarathi_core.ros.graph import TRANSITIONS, GraphClient, GraphError

    if args.transition not in TRANSITIONS:
        return fail(f"unknown transition '{args.transition}'",
                    f"transitions: {', '.join(TRANSITIONS)}", USAGE_ERROR)
    with GraphClient() as graph:
        try:
            node = graph.resolve(args.node)
            ok = graph.change_state(node, args.transition)
            status = graph.status(node)
        except GraphError as exc:
            return fail(exc)
    if not ok:
        return fail(f"{args.transition} of {node} failed: {status.last_error.message or 'no reason given'}",
                    status.last_error.hint)
    print(f"{node}: {status.lifecycle_state.label}")
    return 0


def cmd_param(args: argparse.Namespace) -> int:
    from sarathi_core.cli import params
    from sarathi_core.ros.graph import GraphClient, GraphError

    if args.action in ("get", "set") and not args.name:
        return fail(f"param {args.action} needs a parameter name",
                    f"./sarathi param {args.action} {args.node} NAME" + (" VALUE" if args.action == "set" else ""),
                    USAGE_ERROR)
    if args.action == "set" and args.value is None:
        return fail("param set needs a value", f"./sarathi param set {args.node} {args.name} VALUE", USAGE_ERROR)
    with GraphClient() as graph:
        try:
            node = graph.resolve(args.node)
            if args.action == "list":
                print(params.list_table(graph, node))
            elif args.action == "get":
                print(params.get(graph, node, args.name))
            elif args.action == "forget":
                print(params.forget(graph, node))
            else:
                print(params.set_(graph, node, args.name, args.value))
            return 0
        except (GraphError, params.ParamCliError) as exc:
            return fail(exc)


def cmd_plugins(args: argparse.Namespace) -> int:
    from sarathi_core.bringup.runner import component_classes, load_component
    from sarathi_core.framework.plugins import check_group, discover

    for name in component_classes():
        cls = load_component(name)
        interface = getattr(cls, "PLUGIN_INTERFACE", None)
        if interface is None:
            continue
        working, broken = check_group(interface.GROUP, interface)
        infos = discover(interface.GROUP)
        print(f"{name} ({interface.GROUP}, interface v{interface.INTERFACE_VERSION}):")
        for plugin in working:
            print(f"  {plugin:<20} {infos[plugin].distribution} {infos[plugin].version}")
        for plugin, reason in broken.items():
            print(f"  {plugin:<20} BROKEN: {reason}")
    return 0


def _load_system(path: str | None):
    """Read a config and check its parameters against the installed components and plugins."""
    from sarathi_core.bringup.config import check_parameters, load_config
    from sarathi_core.bringup.runner import component_classes, parameter_specs

    config = load_config(path or default_config(), component_classes())
    return check_parameters(config, {c.name: parameter_specs(c.name) for c in config.components})


def _print_outcomes(bringup) -> bool:
    rows, ok = [], True
    for outcome in bringup.outcomes.values():
        ok &= outcome.ok
        note = "" if outcome.ok else outcome.message + (f" (hint: {outcome.hint})" if outcome.hint else "")
        rows.append({"component": outcome.name, "state": outcome.state, "plugin": outcome.plugin or "-",
                     "activity": f"{outcome.seconds:5.2f} s" if outcome.ok else "failed", "note": note})
    print(status_table(rows).replace("ACTIVITY", "UP AFTER"))
    return ok


def cmd_up(args: argparse.Namespace) -> int:
    from sarathi_core.bringup.manager import Bringup

    try:
        config = _load_system(args.config)
    except SarathiError as exc:
        return fail(exc)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    bringup = Bringup(config, verbose=args.verbose)
    try:
        print(f"bringing up '{config.name}' from {config.source} "
              f"({'one process' if config.compose else 'one process per component'}); logs in {bringup.log_dir}")
        try:
            bringup.start()
        except SarathiError as exc:
            return fail(exc)
        ok = _print_outcomes(bringup)
        active = sum(o.ok for o in bringup.outcomes.values())
        print(f"{active}/{len(bringup.outcomes)} components active after {bringup.startup_s:.2f} s")
        if args.exit_after_start or active == 0:
            if active == 0:
                return fail("no component came up", "see the reasons above and the logs")
            return 0 if ok else 1
        print("running; Ctrl-C stops every component")
        reported: set[str] = set()
        while not stop.wait(0.5):
            for child in bringup.dead_children():
                if child.name not in reported:
                    reported.add(child.name)
                    print(f"component process {child.name} exited with code {child.process.returncode}; "
                          f"log: {child.log_path}", file=sys.stderr)
        return 0
    finally:
        bringup.stop()
        print("stopped every component")


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job: bring up the simulator system, show every component, move the robot."""
    from sarathi_core.bringup.manager import Bringup

    try:
        config = _load_system(args.config)
    except SarathiError as exc:
        return fail(exc)
    print(f"Sarathi demo: bringing up '{config.name}' ({config.source})")
    with Bringup(config) as bringup:
        try:
            bringup.start()
        except SarathiError as exc:
            return fail(exc)
        print(f"\nbring-up took {bringup.startup_s:.2f} s; every component now reports:\n")
        time.sleep(0.2)
        started = [o.name for o in bringup.outcomes.values() if o.ok]
        code = cmd_status(argparse.Namespace(component=None, wait=0.5, names=started))
        ok = all(o.ok for o in bringup.outcomes.values())
        if not ok:
            print("\nsome components did not come up:")
            _print_outcomes(bringup)
        elif bringup.outcomes.get("robot") is not None:
            from sarathi_core.cli.demo import move_robot

            try:
                ok = move_robot(bringup.graph)
            except SarathiError as exc:
                ok = False
                fail(exc)
        print("\ncomponents marked 'pending' run with a placeholder plugin: their interfaces answer "
              "NOT_AVAILABLE until the real plugins land (see README, 'Status').")
        print(f"logs: {bringup.log_dir}")
    return 0 if ok and code == 0 else 1


def cmd_config_check(args: argparse.Namespace) -> int:
    try:
        config = _load_system(args.config)
    except SarathiError as exc:
        return fail(exc)
    print(yaml.safe_dump({"file": config.source, "name": config.name, "compose": config.compose,
                          "bring-up order": [c.name for c in config.components]}, sort_keys=False).strip())
    return 0


# ------------------------------------------------------------------------ main
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sarathi", description="Sarathi motion planning and control.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    up = sub.add_parser("up", help="bring up a system from a config; Ctrl-C stops it")
    up.add_argument("--config", help="system config YAML (default: config/sim.yaml)")
    up.add_argument("--verbose", action="store_true", help="show component output here, not in log files")
    up.add_argument("--exit-after-start", action="store_true", help="stop again once up (for checks)")
    up.set_defaults(func=cmd_up)

    demo = sub.add_parser("demo", help="the main job on the simulator")
    demo.add_argument("--config", help="system config YAML (default: config/sim.yaml)")
    demo.set_defaults(func=cmd_demo)

    status = sub.add_parser("status", help="every component's state, plugin and activity")
    status.add_argument("component", nargs="?", help="only this component")
    status.add_argument("--wait", type=float, default=5.0, help="longest wait for discovery, s")
    status.set_defaults(func=cmd_status)

    param = sub.add_parser("param", help="get, set or list a component's parameters; forget its remembered ones")
    param.add_argument("action", choices=("get", "set", "list", "forget"))
    param.add_argument("node", help="component name, e.g. robot or /sarathi/robot")
    param.add_argument("name", nargs="?")
    param.add_argument("value", nargs="?", help="YAML value: 0.5, true, text, [1, 2]")
    param.set_defaults(func=cmd_param)

    lifecycle = sub.add_parser("lifecycle", help="run a lifecycle transition of a component")
    lifecycle.add_argument("node")
    lifecycle.add_argument("transition", help="configure, activate, deactivate, cleanup, shutdown")
    lifecycle.set_defaults(func=cmd_lifecycle)

    plugins = sub.add_parser("plugins", help="installed plugins of every component")
    plugins.set_defaults(func=cmd_plugins)

    check = sub.add_parser("config", help="check a system config and show its bring-up order")
    check.add_argument("config", nargs="?")
    check.set_defaults(func=cmd_config_check)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        parser.print_help()
        return USAGE_ERROR
    choices = parser._subparsers._group_actions[0].choices  # noqa: SLF001 (argparse has no API)
    if argv[0] not in choices and not argv[0].startswith("-"):
        return fail(f"unknown command '{argv[0]}'",
                    f"commands: {', '.join(choices)}, test, exec, bench, setup", USAGE_ERROR)
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return USAGE_ERROR
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
