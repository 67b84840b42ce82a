"""The ``sarathi`` command line: bring up, inspect and tune a running system.

Run through the entry script (``./sarathi COMMAND``), which sets up the
environment first. Exit codes: 0 success, 1 the operation failed, 2 bad usage.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import re
import signal
import sys
import threading
import time
from collections.abc import Sequence

import yaml

from sarathi_core.framework.errors import ErrorCode, SarathiError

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
    """A fixed-width table of component rows (keys: component, [host,] state, plugin, activity, note)."""
    columns = (
        ("component",) + (("host",) if any("host" in r for r in rows) else ()) + ("state", "plugin", "activity", "note")
    )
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
    return {
        "component": status.name,
        "state": status.lifecycle_state.label,
        "plugin": status.plugin or "-",
        "activity": ACTIVITY_NAMES.get(status.activity, "?"),
        "note": note,
    }


# --------------------------------------------------------------------- commands
def collect_statuses(graph, only: str | None = None, names: list[str] | None = None, settle_s: float = 1.0) -> list:
    """Latest status of every running component (or of `only`, or of the given `names`).

    The event processor's /sarathi/get_status knows every component that has
    published a status; components it has not seen are asked directly.
    """
    from sarathi_core.ros.graph import NAMESPACE, GraphError
    from sarathi_msgs.srv import GetStatus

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
    else:  # and what discovery finds that the event processor has not heard from yet
        nodes = graph.sarathi_nodes(settle_s=1.0)
    for node in nodes:
        if node not in statuses:
            try:
                statuses[node] = graph.status(node, timeout_s=3.0)
            except GraphError as exc:
                if names is not None:  # asked for by name: say what went wrong in its row
                    statuses[node] = _unreachable(node, exc)
                # else discovery listed a node that has just gone; it is not running
    return [statuses[k] for k in sorted(statuses)]


def _unreachable(node: str, exc: SarathiError):
    from sarathi_core.ros.messages import error_msg
    from sarathi_msgs.msg import ComponentStatus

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
        return fail("no Sarathi component is running", "start one with './sarathi up' (or './sarathi demo')")
    rows = [status_row(s) for s in statuses]
    host = getattr(args, "host", None)  # this host of a split system ($SARATHI_HOST_CONFIG)
    if host is not None:  # which host runs each component
        from sarathi_core.bringup.hosts import lookup_table

        where = lookup_table(host)
        for row in rows:
            row["host"] = where.get(row["component"], "?")
    print(status_table(rows))
    for status in statuses:  # a latched fault refuses every goal: say so under the table
        values = {kv.key: kv.value for kv in status.values}
        if values.get("fault"):
            hint = values.get("fault_hint") or "./sarathi reset"
            print(
                f"\nA FAULT IS LATCHED ({status.name}): {values['fault']}\n  every goal is refused until it is "
                f"cleared; hint: {hint}"
            )
    return 0


def cmd_reset(args: argparse.Namespace) -> int:
    """Clear the latched fault (/sarathi/reset); with --robot, first reset the robot's link (/sarathi/robot/reset)."""
    from std_srvs.srv import Trigger

    from sarathi_core.ros.graph import NAMESPACE, GraphClient, GraphError

    with GraphClient() as graph:
        try:
            if args.robot:  # the link first: a fault latched meanwhile is then cleared too
                graph.settle(f"{NAMESPACE}/robot", Trigger, "/sarathi/robot/reset")
                robot = graph.call(Trigger, "/sarathi/robot/reset", Trigger.Request(), timeout_s=10.0)
                print(f"robot: {robot.message}")
                if not robot.success:
                    return fail(f"the robot did not reset: {robot.message}", "check the robot servers")
            graph.settle(f"{NAMESPACE}/event_processor", Trigger, "/sarathi/reset")
            answer = graph.call(Trigger, "/sarathi/reset", Trigger.Request(), timeout_s=5.0)
        except GraphError as exc:
            return fail(exc)
    print(answer.message)
    return 0


def cmd_lifecycle(args: argparse.Namespace) -> int:
    from sarathi_core.ros.graph import TRANSITIONS, GraphClient, GraphError

    if args.transition not in TRANSITIONS:
        return fail(f"unknown transition '{args.transition}'", f"transitions: {', '.join(TRANSITIONS)}", USAGE_ERROR)
    with GraphClient() as graph:
        try:
            node = graph.resolve(args.node)
            ok = graph.change_state(node, args.transition)
            status = graph.status(node)
        except GraphError as exc:
            return fail(exc)
    if not ok:
        return fail(
            f"{args.transition} of {node} failed: {status.last_error.message or 'no reason given'}",
            status.last_error.hint,
        )
    print(f"{node}: {status.lifecycle_state.label}")
    return 0


def cmd_param(args: argparse.Namespace) -> int:
    from sarathi_core.cli import params
    from sarathi_core.ros.graph import GraphClient, GraphError

    if args.action in ("get", "set") and not args.name:
        return fail(
            f"param {args.action} needs a parameter name",
            f"./sarathi param {args.action} {args.node} NAME" + (" VALUE" if args.action == "set" else ""),
            USAGE_ERROR,
        )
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
        rows.append(
            {
                "component": outcome.name,
                "state": outcome.state,
                "plugin": outcome.plugin or "-",
                "activity": f"{outcome.seconds:5.2f} s" if outcome.ok else "failed",
                "note": note,
            }
        )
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
        print(
            f"bringing up '{config.name}' from {config.source} "
            f"({'one process' if config.compose else 'one process per component'}); logs in {bringup.log_dir}"
        )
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
                if child.name in reported:
                    continue
                print(
                    f"process {child.name} exited with code {child.process.returncode}; log: {child.log_path}",
                    file=sys.stderr,
                )
                if not child.components or child.restarts >= config.max_restarts:
                    reported.add(child.name)  # a helper (the simulator) or restarted too often: left down
                    if child.components:
                        print(
                            f"  not restarted: it died {child.restarts + 1} times (max_restarts {config.max_restarts})",
                            file=sys.stderr,
                        )
                    continue
                outcomes = bringup.restart(child)
                print(
                    f"  restarted {child.name}: " + ", ".join(f"{o.name} {o.state}" for o in outcomes), file=sys.stderr
                )
        return 0
    finally:
        bringup.stop()
        print("stopped every component")


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job: bring up the simulator system, show every component, move the robot, record and
    plot the motion into a run folder."""
    from sarathi_core.bringup.manager import Bringup
    from sarathi_core.cli import demo

    try:
        config = _load_system(args.config)
    except SarathiError as exc:
        return fail(exc)
    folder, record, problems = None, False, []
    try:
        folder = demo.run_folder(args.out)
        config, record = demo.recording_into(config, folder), True
    except SarathiError as exc:  # the demo still runs: only its recording is lost
        problems.append(demo.failed("recording", exc))
        print(f"! not recording: {exc.message} (hint: {exc.hint})")
    print(
        f"Sarathi demo: bringing up '{config.name}' ({config.source})"
        + (f"; the run is recorded and plotted into {folder}" if folder is not None else "")
    )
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
            ok = demo.run(bringup.graph, folder, record, problems)
        print(f"logs: {bringup.log_dir}")
    return 0 if ok and code == 0 else 1


def cmd_record(args: argparse.Namespace) -> int:
    from sarathi_core.cli import bags

    try:
        return bags.record(args)
    except SarathiError as exc:
        return fail(exc)


def cmd_replay(args: argparse.Namespace) -> int:
    from sarathi_core.cli import bags

    try:
        return bags.replay(args)
    except SarathiError as exc:
        return fail(exc, code=USAGE_ERROR if exc.code == ErrorCode.INVALID_REQUEST else 1)


def cmd_move(args: argparse.Namespace) -> int:
    from sarathi_core.cli import motion

    return motion.move(args)


def cmd_free(args: argparse.Namespace) -> int:
    from sarathi_core.cli import motion

    return motion.free(args)


def cmd_plan(args: argparse.Namespace) -> int:
    from sarathi_core.cli import motion

    return motion.plan(args)


def cmd_execute(args: argparse.Namespace) -> int:
    from sarathi_core.cli import motion

    return motion.execute(args)


def cmd_scene(args: argparse.Namespace) -> int:
    from sarathi_core.cli import motion

    return motion.scene(args)


def cmd_config_check(args: argparse.Namespace) -> int:
    try:
        config = _load_system(args.config)
    except SarathiError as exc:
        return fail(exc)
    print(
        yaml.safe_dump(
            {
                "file": config.source,
                "name": config.name,
                "compose": config.compose,
                "bring-up order": [c.name for c in config.components],
            },
            sort_keys=False,
        ).strip()
    )
    return 0


def cmd_docs(args: argparse.Namespace) -> int:
    """Rewrite the parameter tables of docs/components/*.md from the code (--check: only say which are stale)."""
    from sarathi_core.docs import params

    docs_dir = pathlib.Path(args.docs_dir) if args.docs_dir else _root() / "docs"
    if not (docs_dir / "components").is_dir():
        return fail(f"no {docs_dir / 'components'} directory", "run from the checkout, or give --docs-dir", USAGE_ERROR)
    try:
        components = params.declared_parameters()
        if args.check:
            staleness = params.stale_pages(docs_dir, components)
            if not staleness.ok:
                print(staleness.report(), file=sys.stderr)
                return 1
            print(f"parameter tables of {len(components)} components are up to date")
            return 0
        written = params.write_pages(docs_dir, components)
    except SarathiError as exc:
        return fail(exc)
    for page in written:
        print(f"rewrote {page}")
    print(f"parameter tables of {len(components)} components: {len(written)} page(s) rewritten")
    return 0


# ------------------------------------------------------------------------ main
#: a comma-separated list of numbers that starts with a negative one (argparse takes it for an option)
_NEGATIVE_LIST = re.compile(r"^-(\d|\.\d)[\d.eE+-]*(,[\d.eE+-]*)+$")


def protect_negative_lists(argv: Sequence[str]) -> list[str]:
    """`argv` with each value like ``-0.17,0.39,...`` marked as a value (argparse takes any
    argument with a space for a positional or an option's value; the numbers' parser strips it)."""
    return [f" {arg}" if _NEGATIVE_LIST.match(arg) else arg for arg in argv]


class _ViaPoint(argparse.Action):
    """--via and --via-pose append (kind, text) to one list, keeping the command line's order."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        points = list(getattr(namespace, self.dest, None) or [])
        points.append(("pose" if option_string == "--via-pose" else "joint", values))
        setattr(namespace, self.dest, points)


def _key_point_options(parser: argparse.ArgumentParser) -> None:
    """The key points of move and plan (read by `sarathi_core.cli.motion.key_points_of`)."""
    parser.add_argument("--joint", metavar="Q1,Q2,...", help="destination in joint space, rad")
    parser.add_argument(
        "--pose",
        metavar="X,Y,Z[,QX,QY,QZ,QW]",
        help="destination pose of --link in the robot's base frame, m (quaternion default: none)",
    )
    parser.add_argument(
        "--via",
        metavar="Q1,Q2,...",
        action=_ViaPoint,
        dest="via",
        help="a joint key point on the way (repeat for more; in order with --via-pose)",
    )
    parser.add_argument(
        "--via-pose", metavar="X,Y,Z[,...]", action=_ViaPoint, dest="via", help="a Cartesian key point on the way"
    )
    parser.add_argument("--link", default="", help="the link of the poses (default: the robot's tip, the tcp)")
    parser.add_argument("--planner", default="", help="planner plugin for this request (default: the planner's)")
    parser.add_argument("--planning-time", type=float, default=0.0, help="s (default: the planner's)")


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
    demo.add_argument(
        "--out", help="folder of the run's bag and plots (default: a new $SARATHI_STATE_DIR/runs/demo-<time>/)"
    )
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

    reset = sub.add_parser("reset", help="clear the latched fault (after removing its cause)")
    reset.add_argument("--robot", action="store_true", help="also reset the robot's link")
    reset.set_defaults(func=cmd_reset)

    lifecycle = sub.add_parser("lifecycle", help="run a lifecycle transition of a component")
    lifecycle.add_argument("node")
    lifecycle.add_argument("transition", help="configure, activate, deactivate, cleanup, shutdown")
    lifecycle.set_defaults(func=cmd_lifecycle)

    plugins = sub.add_parser("plugins", help="installed plugins of every component")
    plugins.set_defaults(func=cmd_plugins)

    check = sub.add_parser("config", help="check a system config and show its bring-up order")
    check.add_argument("config", nargs="?")
    check.set_defaults(func=cmd_config_check)

    record = sub.add_parser(
        "record", help="record topics and requests of the running system into a rosbag2 bag until Ctrl-C"
    )
    record.add_argument(
        "--out",
        help="the bag's directory (a new bag inside it if it is an existing directory; "
        "default: a new one under $SARATHI_STATE_DIR/bags)",
    )
    record.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="topics to record (default: those of the reporter's record_topics default)",
    )
    record.add_argument("--format", default="mcap", choices=("mcap", "sqlite3"), help="storage (default mcap)")
    record.add_argument(
        "--no-requests",
        action="store_true",
        help="leave out the requests (action goals, cancels, results, service calls)",
    )
    record.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (default: Ctrl-C)")
    record.set_defaults(func=cmd_record)

    replay = sub.add_parser(
        "replay",
        help="publish a bag's topics again with their timing, or re-issue its "
        "requests against the running system (--requests)",
    )
    replay.add_argument("bag", help="the bag's directory, its name under $SARATHI_STATE_DIR/bags, or 'latest'")
    replay.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1: as recorded)")
    replay.add_argument("--loop", action="store_true", help="play the topics again and again until Ctrl-C")
    replay.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="only these topics (with --requests: only the requests of these actions/services)",
    )
    replay.add_argument(
        "--requests",
        action="store_true",
        help="re-issue the recorded goals and service calls, in order and with their spacing, "
        "waiting for each goal's result, and print what each returned; only the requests "
        "made from outside the framework (its own, e.g. the command processor's plan_path "
        "and execute_path goals, it makes again while serving them)",
    )
    replay.add_argument(
        "--all-requests", action="store_true", help="with --requests: also re-issue the framework's own requests"
    )
    replay.add_argument(
        "--delay",
        type=float,
        default=1.0,
        help="s to wait after creating the publishers, so that subscribers match (default 1)",
    )
    replay.add_argument(
        "--timeout",
        type=float,
        default=120.0,
        help="longest wait for each goal's result and each call's answer, s (default 120)",
    )
    replay.set_defaults(func=cmd_replay)

    move = sub.add_parser("move", help="plan, time and move through key points (/sarathi/move_to)")
    _key_point_options(move)
    move.add_argument("--generator", default="", help="trajectory generator plugin for this request")
    move.add_argument("--controller", default="", help="controller plugin for this request")
    move.add_argument(
        "--scaling",
        type=float,
        default=0.0,
        help="fraction of the joint velocity and acceleration limits, [0, 1] (0: the default)",
    )
    move.add_argument("--plan-only", action="store_true", help="plan and time, do not move")
    move.add_argument("--out", help="also write the planned path to this YAML file")
    move.set_defaults(func=cmd_move)

    free = sub.add_parser("free", help="move straight in joint space, no planning (/sarathi/free_motion)")
    free.add_argument(
        "--joint", required=True, metavar="Q1,Q2,...", help="the target, rad (one value per active joint)"
    )
    free.add_argument(
        "--scaling", type=float, default=0.0, help="fraction of the joint velocity limits, [0, 1] (0: the default)"
    )
    free.add_argument(
        "--no-collision-check",
        action="store_true",
        help="do not check the straight line for collisions (to leave a collision the robot stands in)",
    )
    free.set_defaults(func=cmd_free)

    plan = sub.add_parser("plan", help="a collision-free path through key points, nothing moved (/sarathi/plan_path)")
    _key_point_options(plan)
    plan.add_argument("--out", help="write the path to this YAML file (for 'execute' and 'plot trajectory --path')")
    plan.set_defaults(func=cmd_plan)

    execute = sub.add_parser("execute", help="move along a path from a YAML file (/sarathi/execute_path)")
    execute.add_argument("file", help="YAML: joint_names: [...], points: [[...], ...] (rad), e.g. from 'plan --out'")
    execute.add_argument("--controller", default="", help="controller plugin for this request")
    execute.add_argument(
        "--scaling",
        type=float,
        default=0.0,
        help="fraction of the joint velocity limits, [0, 1] (0: the controller's default)",
    )
    execute.set_defaults(func=cmd_execute)

    scene = sub.add_parser("scene", help="load, show or change the planning scene")
    actions = scene.add_subparsers(dest="scene_action", metavar="ACTION")
    load = actions.add_parser("load", help="replace the scene by a YAML or Open Inventor file")
    load.add_argument("file")
    load.add_argument("--add", action="store_true", help="add the file's obstacles to the scene instead")
    actions.add_parser("show", help="the scene's obstacles")
    add = actions.add_parser(
        "add",
        help="add an obstacle (m, robot base frame): box NAME X,Y,Z SX,SY,SZ, "
        "sphere NAME X,Y,Z R, cylinder NAME X,Y,Z R,H",
    )
    add.add_argument("kind", choices=("box", "sphere", "cylinder"))
    add.add_argument("name")
    add.add_argument("xyz", metavar="X,Y,Z")
    add.add_argument("size", metavar="SIZE")
    remove = actions.add_parser("remove", help="remove obstacles by name")
    remove.add_argument("names", nargs="+", metavar="NAME")
    scene.set_defaults(func=cmd_scene)

    docs = sub.add_parser("docs", help="rewrite the parameter tables in docs/components/ from the code")
    docs.add_argument("--check", action="store_true", help="change nothing; exit 1 naming the stale pages")
    docs.add_argument("--docs-dir", help="the docs directory (default: docs/ of the checkout)")
    docs.set_defaults(func=cmd_docs)

    from sarathi_core.cli.extensions import load_extensions

    for extension in load_extensions():  # commands of other packages (group sarathi.cli)
        if extension.NAME in sub.choices:
            continue
        own = sub.add_parser(extension.NAME, help=extension.HELP)
        extension.add_arguments(own)
        own.set_defaults(func=extension.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        parser.print_help()
        return USAGE_ERROR
    choices = parser._subparsers._group_actions[0].choices  # noqa: SLF001 (argparse has no API)
    if argv[0] not in choices and not argv[0].startswith("-"):
        return fail(
            f"unknown command '{argv[0]}'", f"commands: {', '.join(choices)}, test, exec, bench, setup", USAGE_ERROR
        )
    args = parser.parse_args(protect_negative_lists(argv))
    if not hasattr(args, "func"):
        parser.print_help()
        return USAGE_ERROR
    try:  # before anything starts rclpy: this host's DDS set-up
        from sarathi_core.bringup.hosts import host_from_environment
        from sarathi_core.framework.settings import state_dir

        args.host = host_from_environment(state_dir() / "hosts")
    except SarathiError as exc:
        return fail(exc)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
