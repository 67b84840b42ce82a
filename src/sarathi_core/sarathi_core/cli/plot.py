"""``sarathi plot trajectory``: PNG plots of what each trajectory generator makes of a path.

Times a path (default: the trajectory bench's 50-point path of the KR5's six arm
joints; or a YAML file with ``joint_names`` and ``points``) with each generator
within the KR5 sixx R850's limits, sampled at 1 kHz, and writes the plots of
`sarathi_planner.trajectory_generator.plots` — no ROS graph is needed.
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Sequence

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
        raise SarathiError("--generators names no generator", code=ErrorCode.INVALID_REQUEST,
                           hint=f"e.g. --generators {','.join(DEFAULT_GENERATORS)}")
    return names


def check_scaling(value: float) -> float:
    """`value` if it is in (0, 1].

    Raises:
        SarathiError: INVALID_REQUEST otherwise.
    """
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise SarathiError(f"--velocity-scaling {value} is outside (0, 1]", code=ErrorCode.INVALID_REQUEST,
                           hint="give a fraction of the joint velocity limits, e.g. 0.5 (1: the full limits)")
    return value


def plot_trajectories(generators: Sequence[str], velocity_scaling: float = 1.0,
                      out_dir: str | pathlib.Path = "plots", path_file: str | pathlib.Path | None = None
                      ) -> list[pathlib.Path]:
    """Time the path with each of `generators` and write the plots into `out_dir`; the paths written.

    Raises:
        SarathiError: UNKNOWN_PLUGIN for a generator that is not installed (before anything is
            timed), INVALID_REQUEST for a scaling outside (0, 1] or a path file that cannot be
            used, and the generator's own errors (e.g. JOINT_LIMITS_VIOLATED for a point
            outside the limits).
    """
    from sarathi_planner.trajectory_generator import plots, reference
    from sarathi_robot_kuka.description import ACTIVE_JOINTS

    check_scaling(velocity_scaling)
    available = reference.available_generators()
    unknown = [name for name in generators if name not in available]
    if unknown:
        raise SarathiError(f"not an installed trajectory generator: {', '.join(repr(n) for n in unknown)}",
                           code=ErrorCode.UNKNOWN_PLUGIN,
                           hint=f"--generators takes a comma-separated list of: {', '.join(available)}")
    plugins = {name: reference.generator(name) for name in generators}
    if path_file is None:
        limits = reference.arm_limits(velocity_scaling=velocity_scaling)
        joint_names, waypoints = list(ACTIVE_JOINTS), reference.reference_path(limits)
        note = f"the bench's {len(waypoints)}-point path"
    else:
        joint_names, waypoints = reference.read_path_file(path_file)
        limits = reference.arm_limits(joint_names, velocity_scaling)
        note = f"{pathlib.Path(path_file).name} ({len(waypoints)} points)"
    note += f", KR5 sixx R850 limits{f' x {velocity_scaling:g} velocity' if velocity_scaling != 1.0 else ''}"
    trajectories = {name: plugin.generate(waypoints, limits, plots.PLOT_PERIOD_S) for name, plugin in plugins.items()}
    jerk = {name: reference.jerk_limits(plugin, limits) for name, plugin in plugins.items()}
    return plots.write_plots(trajectories, limits, joint_names, out_dir, jerk, note)
