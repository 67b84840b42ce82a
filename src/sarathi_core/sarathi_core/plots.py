"""Plots of timed trajectories: what each generator makes of a path, and how they compare.

`write_plots` writes, for trajectories of the same path (one per generator), one PNG
per generator with four stacked panels against time — position, velocity,
acceleration and jerk of every joint, one line per joint — with the velocity,
acceleration and (where the generator keeps one) jerk limits drawn as dashed lines
at ± the limit in the joint's colour (joints that share a limit share the line, in
alternating dashes of their colours), and one comparison PNG: the speed
max_j |qd_j| / vmax_j and acceleration max_j |qdd_j| / amax_j of the limiting joint
against normalised time t / T, for every generator.

`write_execution_plot` draws how a trajectory was executed: each joint's recorded
position (solid) over the planned trajectory's (dashed), one panel per joint, against
time from the start of the execution (``sarathi demo`` writes it from its recording).

The jerk is the finite difference of the sampled accelerations: sample the
trajectories at `PLOT_PERIOD_S` (1 kHz) to see it as a controller at that rate
would. Drawing uses matplotlib's Agg canvas directly (no pyplot, no global backend),
so it works without a display and in any thread.
"""

from __future__ import annotations

import logging
import pathlib
from collections.abc import Mapping, Sequence

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.trajectory import Trajectory
from sarathi_core.robot.limits import TimingLimits

logger = logging.getLogger(__name__)

#: sample period for plotting, s: the jerk is differenced at 1 kHz
PLOT_PERIOD_S = 0.001
#: size of every PNG, px (at DPI dots per inch)
WIDTH_PX, HEIGHT_PX, DPI = 1200, 1000, 100
#: length of one dash of a limit line, points
DASH_PT = 5.0


def write_plots(
    trajectories: Mapping[str, Trajectory],
    limits: TimingLimits,
    joint_names: Sequence[str],
    out_dir: str | pathlib.Path,
    jerk_limits: Mapping[str, np.ndarray | None] | None = None,
    note: str = "",
    comparison: bool = True,
) -> list[pathlib.Path]:
    """Write ``trajectory_<generator>.png`` for each of `trajectories` (generator name -> trajectory,
    positions etc. shape (n, dof)) and, with `comparison`, ``trajectory_comparison.png`` into `out_dir`
    (made if missing).

    Args:
        limits: the velocity and acceleration limits (rad/s, rad/s^2, shape (dof,)) the
            trajectories were timed within.
        joint_names: shape (dof,), the legend's names.
        jerk_limits: generator name -> its jerk limits (rad/s^3, shape (dof,)), or None / absent
            where the generator keeps none.
        note: a line added to every title, e.g. what the path is.

        comparison: also write the comparison of the generators.

    Returns:
        The paths written, the generators' in the order given, then the comparison.

    Raises:
        SarathiError: INVALID_REQUEST for no trajectories, or a trajectory whose number of
            joints is not that of `joint_names` and `limits`.
    """
    from matplotlib.figure import Figure

    if not trajectories:
        raise SarathiError(
            "there is no trajectory to plot",
            code=ErrorCode.INVALID_REQUEST,
            hint="time the path with at least one generator",
        )
    velocity, acceleration = (np.asarray(v, dtype=float) for v in (limits.velocity, limits.acceleration))
    dof = len(joint_names)
    for name, trajectory in trajectories.items():
        joints = trajectory.positions.shape[1] if trajectory.positions.ndim == 2 else 0
        if joints != dof or velocity.shape != (dof,) or acceleration.shape != (dof,):
            raise SarathiError(
                f"the {name} trajectory has {joints} joints and the limits {velocity.size} and "
                f"{acceleration.size}, but {dof} joint names are given",
                code=ErrorCode.INVALID_REQUEST,
                hint="give one name and one velocity and acceleration limit per joint of the "
                "trajectories, in their order",
            )
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jerk_limits = jerk_limits or {}
    colors = [f"C{j % 10}" for j in range(dof)]

    written = []
    for name, trajectory in trajectories.items():
        figure = Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI, layout="constrained")
        axes = figure.subplots(4, 1, sharex=True)
        times = trajectory.times
        jerk, jerk_times, period_ms = _jerk(trajectory)
        panels = (
            (trajectory.positions, times, "position, rad", None),
            (trajectory.velocities, times, "velocity, rad/s", velocity),
            (trajectory.accelerations, times, "acceleration, rad/s²", acceleration),
            (jerk, jerk_times, f"jerk, rad/s³\n(differences at {period_ms:g} ms)", jerk_limits.get(name)),
        )
        for axis, (values, x, label, limit) in zip(axes, panels):
            for j in range(dof):
                axis.plot(x, values[:, j], color=colors[j], linewidth=1.2, label=joint_names[j])
            if limit is not None:
                _draw_limits(axis, np.asarray(limit, dtype=float), colors)
                low, high = axis.get_ylim()
                margin = 1.08 * float(np.max(limit))
                axis.set_ylim(min(low, -margin), max(high, margin))
            axis.set_ylabel(label)
            axis.grid(True, alpha=0.3)
        axes[-1].set_xlabel("time, s")
        axes[-1].set_xlim(0.0, max(trajectory.duration, 1e-9))
        handles, labels = axes[0].get_legend_handles_labels()
        figure.legend(handles, labels, loc="outside right upper", frameon=False, fontsize=11)
        kept = (
            "velocity, acceleration and jerk limits"
            if jerk_limits.get(name) is not None
            else "velocity and acceleration limits (no jerk limit)"
        )
        figure.suptitle(
            f"{name}: {trajectory.duration:.3f} s{', ' + note if note else ''}\ndashed: ± the {kept}", fontsize=13
        )
        written.append(_save(figure, out / f"trajectory_{name}.png"))
    if comparison:
        written.append(
            _save(_comparison(trajectories, velocity, acceleration, note), out / "trajectory_comparison.png")
        )
    return written


def write_execution_plot(
    planned: Trajectory,
    executed_times_s: np.ndarray,
    executed_positions: np.ndarray,
    joint_names: Sequence[str],
    path: str | pathlib.Path,
    note: str = "",
) -> pathlib.Path:
    """Write a PNG of an executed motion against its planned trajectory: one panel per joint, the
    recorded position solid over the planned one dashed, in the joint's colour.

    Args:
        planned: the trajectory, times from 0 (the start of the execution), positions shape (n, dof), rad.
        executed_times_s: shape (m,), s from the start of the execution (may begin before 0).
        executed_positions: shape (m, dof), rad, the joints of `joint_names` in their order.
        joint_names: shape (dof,), the panels' names.
        path: the PNG to write (its directory is made if missing).
        note: a line added to the title, e.g. which controller executed the motion.

    Returns:
        `path`.

    Raises:
        SarathiError: INVALID_REQUEST for no executed samples, or arrays whose shapes do not match
            `joint_names`.
    """
    from matplotlib.figure import Figure

    times = np.asarray(executed_times_s, dtype=float)
    executed = np.asarray(executed_positions, dtype=float)
    dof = len(joint_names)
    if times.size == 0:
        raise SarathiError(
            "there is no executed motion to plot",
            code=ErrorCode.INVALID_REQUEST,
            hint="record the robot's /joint_states while it moves",
        )
    if executed.shape != (times.size, dof) or planned.positions.ndim != 2 or planned.positions.shape[1] != dof:
        raise SarathiError(
            f"the executed positions have shape {executed.shape} for {times.size} times and the "
            f"plan {planned.positions.shape}, but {dof} joint names are given",
            code=ErrorCode.INVALID_REQUEST,
            hint="give one column per joint name, in their order, and one row per time",
        )
    figure = Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI, layout="constrained")
    axes = np.atleast_1d(figure.subplots(dof, 1, sharex=True))
    for j, axis in enumerate(axes):
        axis.plot(
            planned.times,
            planned.positions[:, j],
            color=f"C{j % 10}",
            linewidth=1.4,
            linestyle=(0.0, (DASH_PT, DASH_PT * 0.6)),
            label="planned",
        )
        axis.plot(times, executed[:, j], color=f"C{j % 10}", linewidth=1.2, label="executed")
        axis.set_ylabel(f"{joint_names[j]}, rad")
        axis.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", ncol=2, fontsize=10, framealpha=1.0)
    axes[-1].set_xlabel("time from the start of the execution, s")
    axes[-1].set_xlim(min(0.0, float(times[0])), max(planned.duration, float(times[-1]), 1e-9))
    figure.suptitle(
        f"executed (solid, {times.size} samples over {times[-1] - times[0]:.2f} s) against the "
        f"planned trajectory (dashed, {planned.duration:.2f} s){chr(10) + note if note else ''}",
        fontsize=13,
    )
    out = pathlib.Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return _save(figure, out)


def _save(figure, path: pathlib.Path) -> pathlib.Path:
    """Render `figure` with Agg and write it as a PNG of at most 256 colours (lines on white
    need no more; a third of the size of a full-colour PNG)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    image.convert("RGB").quantize(256, dither=Image.Dither.NONE).save(path, optimize=True)
    logger.info("wrote %s", path)
    return path


def _jerk(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray, float]:
    """Finite-difference jerk, shape (n - 1, dof), rad/s^3, at the midpoints of the samples, and
    the sample period in ms."""
    dt = np.diff(trajectory.times)
    if len(dt) == 0:
        return np.zeros((0, trajectory.accelerations.shape[1])), np.zeros(0), 0.0
    jerk = np.diff(trajectory.accelerations, axis=0) / dt[:, None]
    return jerk, trajectory.times[:-1] + dt / 2.0, round(float(np.median(dt)) * 1e3, 3)


def _draw_limits(axis, limit: np.ndarray, colors: Sequence[str]) -> None:
    """Dashed lines at ± each joint's limit; joints with the same limit take turns along one line."""
    groups: list[list[int]] = []
    for j, value in enumerate(limit):
        group = next((g for g in groups if np.isclose(limit[g[0]], value, rtol=1e-9)), None)
        if group is None:
            groups.append([j])
        else:
            group.append(j)
    for group in groups:
        k = len(group)
        for slot, j in enumerate(group):
            dashes = (slot * DASH_PT, (DASH_PT, (k - 1) * DASH_PT)) if k > 1 else (0.0, (DASH_PT, DASH_PT * 0.6))
            for sign in (1.0, -1.0):
                axis.axhline(sign * limit[j], color=colors[j], linewidth=1.1, linestyle=dashes)


def _comparison(trajectories: Mapping[str, Trajectory], velocity: np.ndarray, acceleration: np.ndarray, note: str):
    """The figure of every generator's max_j |qd_j| / vmax_j and max_j |qdd_j| / amax_j against t / T."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(WIDTH_PX / DPI, HEIGHT_PX / DPI), dpi=DPI, layout="constrained")
    axes = figure.subplots(2, 1, sharex=True)
    for index, (name, trajectory) in enumerate(trajectories.items()):
        time = trajectory.times / max(trajectory.duration, 1e-9)
        label = f"{name} ({trajectory.duration:.3f} s)"
        axes[0].plot(
            time,
            np.max(np.abs(trajectory.velocities) / velocity, axis=1),
            color=f"C{index % 10}",
            linewidth=1.4,
            label=label,
        )
        axes[1].plot(
            time,
            np.max(np.abs(trajectory.accelerations) / acceleration, axis=1),
            color=f"C{index % 10}",
            linewidth=1.2,
            label=label,
        )
    for axis, label in zip(axes, ("speed: max over joints |qd| / vmax", "acceleration: max over joints |qdd| / amax")):
        axis.axhline(1.0, color="black", linewidth=1.1, linestyle=(0.0, (DASH_PT, DASH_PT * 0.6)))
        axis.set_ylabel(label)
        axis.set_ylim(0.0, 1.2)
        axis.grid(True, alpha=0.3)
    axes[0].legend(loc="upper center", ncol=len(trajectories), fontsize=11, framealpha=1.0)
    axes[-1].set_xlabel("normalised time t / T (T: each generator's duration)")
    axes[-1].set_xlim(0.0, 1.0)
    figure.suptitle(
        "The generators on the same path: the limiting joint's speed and acceleration as "
        f"fractions of its limits{chr(10) + note if note else ''}\ndashed: the limit",
        fontsize=13,
    )
    return figure
