"""``sarathi plot trajectory``: PNG plots of what each trajectory generator makes of a path.

A command of the ``sarathi`` CLI registered by this package (group ``sarathi.cli``).
Times a path (default: the trajectory bench's 50-point path of the robot's active
joints; or a YAML file with ``joint_names`` and ``points``) with each generator within
the limits of a robot plugin's URDF (default: the robot of config/sim.yaml), sampled at
1 kHz, and writes the plots of `sarathi_core.plots` — no ROS graph is needed.
"""

from __future__ import annotations

import argparse
import math
import os
import pathlib
from collections.abc import Sequence

from sarathi_core.cli.extensions import CommandExtension
from sarathi_core.framework.errors import ErrorCode, SarathiError

DEFAULT_GENERATORS = ("toppra", "spline_scaling", "ruckig")


def generator_names(text: str | None) -> list[str]:
    """The names of a comma-separated list, in order, without blanks and repeats; None: the defaults.

    Raises:
        SarathiError: INVALID_REQUEST for a list without a name.
    """
    if text is None:
        return list(DEFAULT_GENERATORS)
    names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    if not names:
        raise SarathiError(
            "--generators names no generator",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"e.g. --generators {','.join(DEFAULT_GENERATORS)}",
        )
    return names


def check_scaling(value: float) -> float:
    """`value` if it is in (0, 1].

    Raises:
        SarathiError: INVALID_REQUEST otherwise.
    """
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise SarathiError(
            f"--velocity-scaling {value} is outside (0, 1]",
            code=ErrorCode.INVALID_REQUEST,
            hint="give a fraction of the joint velocity limits, e.g. 0.5 (1: the full limits)",
        )
    return value


def default_robot() -> str:
    """The robot plugin of the default system config (config/sim.yaml under $SARATHI_ROOT)."""
    import yaml

    config = pathlib.Path(os.environ.get("SARATHI_ROOT", pathlib.Path.cwd())) / "config" / "sim.yaml"
    try:
        robot = (yaml.safe_load(config.read_text()).get("components") or {}).get("robot") or {}
        return str(robot.get("plugin") or "mock")
    except (OSError, yaml.YAMLError, AttributeError) as exc:
        raise SarathiError(
            f"cannot read the robot of {config}: {exc}",
            code=ErrorCode.INVALID_REQUEST,
            hint="name a robot plugin: --robot NAME (./sarathi plugins lists them)",
        ) from exc


def plot_trajectories(
    generators: Sequence[str],
    velocity_scaling: float = 1.0,
    out_dir: str | pathlib.Path = "plots",
    path_file: str | pathlib.Path | None = None,
    robot: str | None = None,
) -> list[pathlib.Path]:
    """Time the path with each of `generators` within the limits of the robot plugin `robot`
    (None: `default_robot`) and write the plots into `out_dir`; the paths written.

    Raises:
        SarathiError: UNKNOWN_PLUGIN for a generator that is not installed (before anything is
            timed), INVALID_REQUEST for a scaling outside (0, 1] or a path file that cannot be
            used, and the generator's own errors (e.g. JOINT_LIMITS_VIOLATED for a point
            outside the limits).
    """
    from sarathi_core import plots
    from sarathi_core.framework.path_file import read_path_file
    from sarathi_core.robot.describe import describe_robot_plugin
    from sarathi_planner.trajectory_generator import reference

    check_scaling(velocity_scaling)
    available = reference.available_generators()
    unknown = [name for name in generators if name not in available]
    if unknown:
        raise SarathiError(
            f"not an installed trajectory generator: {', '.join(repr(n) for n in unknown)}",
            code=ErrorCode.UNKNOWN_PLUGIN,
            hint=f"--generators takes a comma-separated list of: {', '.join(available)}",
        )
    plugins = {name: reference.generator(name) for name in generators}
    description = describe_robot_plugin(robot or default_robot())
    if path_file is None:
        joint_names = list(description.active_joints)
        limits = reference.arm_limits(description.urdf, joint_names, velocity_scaling)
        waypoints = reference.reference_path(limits)
        note = f"the bench's {len(waypoints)}-point path"
    else:
        joint_names, waypoints = read_path_file(path_file)
        limits = reference.arm_limits(description.urdf, joint_names, velocity_scaling)
        note = f"{pathlib.Path(path_file).name} ({len(waypoints)} points)"
    note += f", {description.name} limits{f' x {velocity_scaling:g} velocity' if velocity_scaling != 1.0 else ''}"
    trajectories = {name: plugin.generate(waypoints, limits, plots.PLOT_PERIOD_S) for name, plugin in plugins.items()}
    jerk = {name: reference.jerk_limits(plugin, limits) for name, plugin in plugins.items()}
    return plots.write_plots(trajectories, limits, joint_names, out_dir, jerk, note)


class PlotCommand(CommandExtension):
    """``sarathi plot trajectory [--generators A,B] [--velocity-scaling S] [--path F] [--robot R] [--out D]``."""

    NAME = "plot"
    HELP = (
        "PNG plots of position, velocity, acceleration and jerk of each trajectory generator, limits "
        "drawn (no running system needed)"
    )

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("what", choices=("trajectory",))
        parser.add_argument(
            "--generators", help=f"comma-separated generator plugins (default: {','.join(DEFAULT_GENERATORS)})"
        )
        parser.add_argument(
            "--velocity-scaling",
            type=float,
            default=1.0,
            help="fraction of the joint velocity limits, in (0, 1] (default 1)",
        )
        parser.add_argument("--out", help="directory for the PNGs (default: plots/ under the current directory)")
        parser.add_argument(
            "--path",
            help="YAML file with joint_names and points: [[...], ...] (rad); "
            "default: the trajectory bench's 50-point path of the robot",
        )
        parser.add_argument(
            "--robot", help="robot plugin whose URDF limits apply (default: the robot of config/sim.yaml)"
        )

    def run(self, args: argparse.Namespace) -> int:
        from sarathi_core.cli.main import USAGE_ERROR, fail

        try:
            check_scaling(args.velocity_scaling)
            names = generator_names(args.generators)
        except SarathiError as exc:
            return fail(exc, code=USAGE_ERROR)
        try:
            paths = plot_trajectories(
                names, args.velocity_scaling, args.out or pathlib.Path.cwd() / "plots", args.path, args.robot
            )
        except SarathiError as exc:
            return fail(exc, code=USAGE_ERROR if exc.code == ErrorCode.UNKNOWN_PLUGIN else 1)
        for path in paths:
            print(path)
        return 0
