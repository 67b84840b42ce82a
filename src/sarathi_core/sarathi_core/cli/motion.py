"""``sarathi move``, ``plan``, ``execute`` and ``scene``: motion and the planning scene from the
command line, on top of the client library (`sarathi_core.client`).

Values are comma-separated: joint values in rad (``0,-1.57,1.57,0,1.2,0``), a pose as
``x,y,z`` (m) or ``x,y,z,qx,qy,qz,qw`` in the robot's base frame. While a goal runs, a
progress bar shows its stage (a line redrawn on a terminal, one line per stage otherwise);
Ctrl-C cancels it and the robot stops.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any, TextIO

import numpy as np
import yaml

from sarathi_core.cli.main import USAGE_ERROR, fail
from sarathi_core.client import types as t
from sarathi_core.framework.errors import CancelledError, InvalidRequestError, SarathiError


# ------------------------------------------------------------------ values
def numbers(text: str, what: str) -> list[float]:
    """``"0,-1.57,1.57"`` -> [0.0, -1.57, 1.57]; refuses anything that is not a list of numbers."""
    try:
        values = [float(v) for v in text.strip().split(",")]
    except ValueError:
        raise InvalidRequestError(
            f"{what} {text.strip()!r} is not a comma-separated list of numbers",
            hint="e.g. 0,-1.57,1.57,0,1.2,0 (no spaces)",
        ) from None
    return values


def joint_point(text: str, what: str = "--joint") -> t.JointKeyPoint:
    return t.joint(numbers(text, what))


def pose_point(text: str, link: str = "", what: str = "--pose") -> t.PoseKeyPoint:
    values = numbers(text, what)
    if len(values) not in (3, 7):
        raise InvalidRequestError(
            f"{what} takes x,y,z or x,y,z,qx,qy,qz,qw, not {len(values)} numbers",
            hint="metres in the robot's base frame, then a unit quaternion "
            "(default 0,0,0,1: the base frame's own orientation)",
        )
    return t.pose(values[:3], values[3:] or (0.0, 0.0, 0.0, 1.0), link=link)


def key_points_of(args: argparse.Namespace) -> list[t.KeyPoint]:
    """The via points in the order given, then the destination (``--joint`` or ``--pose``)."""
    if (args.joint is None) == (args.pose is None):
        raise InvalidRequestError(
            "give the destination: --joint Q1,Q2,... or --pose X,Y,Z[,QX,QY,QZ,QW]",
            hint="and optionally --via / --via-pose key points on the way",
        )
    points = [
        joint_point(text, "--via") if kind == "joint" else pose_point(text, args.link, "--via-pose")
        for kind, text in args.via or ()
    ]
    points.append(joint_point(args.joint) if args.joint is not None else pose_point(args.pose, args.link))
    return points


# ---------------------------------------------------------------- progress
class Progress:
    """A progress bar of a goal's stages: redrawn in place (\\r) on a terminal, else one line per stage."""

    def __init__(self, stream: TextIO | None = None, width: int = 30) -> None:
        self.stream = stream if stream is not None else sys.stdout
        self.tty = self.stream.isatty()
        self.width = width
        self.stage: str | None = None
        self._last: t.Feedback | None = None
        self._closed = False
        self._lock = threading.Lock()

    def _draw(self, feedback: t.Feedback) -> None:
        filled = round(self.width * min(1.0, max(0.0, feedback.progress)))
        extra = f"  tracking error {feedback.tracking_error * 1000:.1f} mrad" if feedback.stage == "executing" else ""
        self.stream.write(
            f"\r{feedback.stage:<10} [{'#' * filled}{'.' * (self.width - filled)}] "
            f"{feedback.progress * 100:3.0f}%{extra}   "
        )
        self.stream.flush()

    def update(self, feedback: t.Feedback | None) -> None:
        """Show `feedback` (called from the client's thread for each feedback message)."""
        with self._lock:
            if feedback is None or self._closed:
                return
            if feedback.stage != self.stage:
                self._end_stage()
                if not self.tty:
                    self.stream.write(f"{feedback.stage} ...\n")
                    self.stream.flush()
                self.stage = feedback.stage
            self._last = feedback
            if self.tty:
                self._draw(feedback)

    def _end_stage(self) -> None:
        """On a terminal: the stage's bar at 100 %, and a new line."""
        if self.tty and self._last is not None:
            self._draw(dataclasses.replace(self._last, progress=1.0))
            self.stream.write("\n")
            self.stream.flush()
        self._last = None

    def close(self, finished: bool = False) -> None:
        """End the display; `finished`: the last stage completed (its bar drawn full)."""
        with self._lock:
            if not self._closed and self.tty and self._last is not None:
                if finished:
                    self._end_stage()
                else:
                    self.stream.write("\n")
                    self.stream.flush()
            self._closed = True


def follow(handle: Any, progress: Progress) -> Any:
    """The handle's result; Ctrl-C cancels the goal (the robot stops) and raises CancelledError."""
    try:
        result = handle.result()
    except KeyboardInterrupt:
        progress.close()
        print("cancelling ...", file=sys.stderr)
        handle.cancel(timeout=15.0)
        raise CancelledError("cancelled (Ctrl-C); the robot was stopped", hint="run the command again") from None
    except BaseException:
        progress.close()
        raise
    progress.close(finished=True)
    return result


# --------------------------------------------------------------- summaries
def _ms(seconds: float) -> str:
    return f"{seconds * 1000:.1f} ms"


def plan_summary(result: t.PlanResult | t.MoveResult) -> str:
    length = result.length if isinstance(result, t.PlanResult) else _joint_length(result.path)
    return (
        f"planned with {result.planner} in {_ms(result.planning_time)}: {len(result.path)} waypoints, "
        f"{length:.2f} rad of joint motion"
    )


def _joint_length(path: Any) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


def move_summary(result: t.MoveResult) -> list[str]:
    lines = [
        plan_summary(result),
        f"timed with {result.trajectory_generator} in {_ms(result.timing_time)}: trajectory of {result.duration:.2f} s",
    ]
    if result.plan_only:
        lines.append("not moved (--plan-only)")
    else:
        lines.append(
            f"moved with {result.controller} in {result.execution_time:.2f} s: final error "
            f"{result.final_error * 1000:.2f} mrad"
        )
    return lines


def write_path(file: str | pathlib.Path, joint_names: Sequence[str], path: Any, note: str) -> None:
    """A path file (``joint_names``, ``points``, rad): what ``execute`` and ``plot trajectory --path`` read."""
    data = {"joint_names": list(joint_names), "points": [[round(float(v), 9) for v in row] for row in path]}
    text = yaml.safe_dump(data, default_flow_style=None, sort_keys=False)
    pathlib.Path(file).write_text(f"# {note}\n{text}")


# ---------------------------------------------------------------- commands
def _usage(exc: SarathiError) -> int:
    return fail(exc, code=USAGE_ERROR)


def _connect() -> Any:
    from sarathi_core.client import Sarathi  # rclpy only once a command runs

    return Sarathi(name="sarathi_cli")


def _goal(start: Callable[[Any, Callable[[t.Feedback], None]], Any]) -> Any:
    """Connect, start a goal with ``start(sarathi, on_feedback)`` (wait=False), show its progress
    and return its result."""
    progress = Progress()
    with _connect() as sarathi:
        return follow(start(sarathi, progress.update), progress)


def _write_out(file: str | None, result: Any, command: str) -> None:
    if file:
        write_path(file, result.joint_names, result.path, f"{plan_summary(result)} (./sarathi {command})")
        print(f"path written to {file}; move along it with ./sarathi execute {file}")


def move(args: argparse.Namespace) -> int:
    try:
        points = key_points_of(args)
        scaling = t.check_scaling(args.scaling, "--scaling")
        t.check_non_negative(args.planning_time, "--planning-time")
    except SarathiError as exc:
        return _usage(exc)
    try:
        result = _goal(
            lambda sarathi, shown: sarathi.move_to(
                *points,
                planner=args.planner,
                generator=args.generator,
                controller=args.controller,
                velocity_scaling=scaling,
                acceleration_scaling=scaling,
                planning_time=args.planning_time,
                plan_only=args.plan_only,
                on_feedback=shown,
                wait=False,
            )
        )
    except SarathiError as exc:
        return fail(exc)
    print("\n".join(move_summary(result)))
    _write_out(args.out, result, "move")
    return 0


def free(args: argparse.Namespace) -> int:
    """A free motion: straight in joint space to ``--joint``, no planning (``/sarathi/free_motion``); the
    straight line is checked for collisions unless ``--no-collision-check`` (a way out of a collision)."""
    try:
        target = joint_point(args.joint)
        scaling = t.check_scaling(args.scaling, "--scaling")
    except SarathiError as exc:
        return _usage(exc)
    try:
        result = _goal(
            lambda sarathi, shown: sarathi.free_motion(
                target,
                velocity_scaling=scaling,
                skip_collision_check=args.no_collision_check,
                on_feedback=shown,
                wait=False,
            )
        )
    except SarathiError as exc:
        return fail(exc)
    checked = "not checked for collisions (--no-collision-check)" if args.no_collision_check else "checked free"
    print(f"moved straight ({checked}): final error {result.final_error * 1000:.2f} mrad")
    return 0


def plan(args: argparse.Namespace) -> int:
    try:
        points = key_points_of(args)
        t.check_non_negative(args.planning_time, "--planning-time")
    except SarathiError as exc:
        return _usage(exc)
    try:
        result = _goal(
            lambda sarathi, shown: sarathi.plan(
                *points, planner=args.planner, planning_time=args.planning_time, on_feedback=shown, wait=False
            )
        )
    except SarathiError as exc:
        return fail(exc)
    print(plan_summary(result))
    _write_out(args.out, result, "plan")
    return 0


def execute(args: argparse.Namespace) -> int:
    from sarathi_core.framework.path_file import read_path_file

    try:
        scaling = t.check_scaling(args.scaling, "--scaling")
    except SarathiError as exc:
        return _usage(exc)
    try:
        joint_names, path = read_path_file(args.file)
        result = _goal(
            lambda sarathi, shown: sarathi.execute(
                path,
                joint_names=joint_names,
                controller=args.controller,
                velocity_scaling=scaling,
                on_feedback=shown,
                wait=False,
            )
        )
    except SarathiError as exc:
        return fail(exc)
    print(
        f"moved with {result.controller} in {result.execution_time:.2f} s: final error "
        f"{result.final_error * 1000:.2f} mrad, largest tracking error {result.max_tracking_error * 1000:.2f} mrad"
    )
    return 0


SHAPE_USAGE = "box NAME X,Y,Z SX,SY,SZ | sphere NAME X,Y,Z R | cylinder NAME X,Y,Z R,H"


def obstacle_of(kind: str, name: str, xyz: str, size: str) -> t.Obstacle:
    """An obstacle from ``scene add`` arguments (m, in the robot's base frame)."""
    position, dimensions = numbers(xyz, f"{kind} position"), numbers(size, f"{kind} size")
    if kind == "box":
        return t.box(name, dimensions, position)
    if kind == "sphere":
        if len(dimensions) != 1:
            raise InvalidRequestError(f"a sphere takes one size, its radius; not {size}", hint=SHAPE_USAGE)
        return t.sphere(name, dimensions[0], position)
    if len(dimensions) != 2:
        raise InvalidRequestError(f"a cylinder takes its radius and height, R,H; not {size}", hint=SHAPE_USAGE)
    return t.cylinder(name, dimensions[0], dimensions[1], position)


def scene_table(scene: t.Scene) -> str:
    rows = [("ID", "SHAPE", "POSITION (m)", "SIZE (m)", "")]
    for obstacle in scene.obstacles:
        for k, part in enumerate(obstacle.parts):
            size = (
                f"{len(part.triangles)} triangles"
                if part.kind == "mesh"
                else ", ".join(f"{label} {v:.3g}" for label, v in zip(t.SHAPE_DIMENSIONS[part.kind], part.dimensions))
            )
            rows.append(
                (
                    obstacle.id if k == 0 else "",
                    part.kind,
                    ", ".join(f"{v:.3f}" for v in part.xyz),
                    size,
                    "visual only" if obstacle.visual_only and k == 0 else "",
                )
            )
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    table = "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths + [0])).rstrip() for r in rows)
    return (
        f"scene revision {scene.revision}: {len(scene.obstacles)} obstacle(s) around {scene.robot_name}, "
        f"positions in {scene.base_frame}\n{table}"
    )


def scene(args: argparse.Namespace) -> int:

    if args.scene_action is None:
        return fail(
            "scene needs an action",
            "./sarathi scene load FILE | show | add " + SHAPE_USAGE + " | remove NAME",
            USAGE_ERROR,
        )
    try:
        obstacle = obstacle_of(args.kind, args.name, args.xyz, args.size) if args.scene_action == "add" else None
    except SarathiError as exc:
        return _usage(exc)
    try:
        with _connect() as sarathi:
            if args.scene_action == "show":
                print(scene_table(sarathi.get_scene()))
                return 0
            if args.scene_action == "load":
                change = sarathi.set_scene(args.file, mode="add" if args.add else "replace")
            elif args.scene_action == "add":
                change = sarathi.set_scene(obstacle, mode="add")
            else:
                change = sarathi.remove_objects(*args.names)
    except SarathiError as exc:
        return fail(exc)
    print(
        f"scene revision {change.revision}: {len(change.object_ids)} obstacle(s): "
        f"{', '.join(change.object_ids) or 'none'}"
    )
    return 0
