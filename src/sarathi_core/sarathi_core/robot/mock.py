"""A robot without hardware, for any URDF: what it is told becomes its state.

Like ros2_control's mock components: no physics and no link to lose. A streamed
set-point is the next reading's position; a PTP goal is approached at each joint's
velocity limit (scaled to arrive together) and acceleration is not modelled. Readings
come every `cycle_s` from a thread of the plugin, as a real robot's would.

Robot packages without a driver yet subclass `MockRobot` and override `_describe`
(the Panda example of docs/contributing.md does).
"""

from __future__ import annotations

import threading
import time
from typing import ClassVar

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import PluginContext
from sarathi_core.robot.interface import RobotDescription, RobotPlugin, RobotReading
from sarathi_core.robot.urdf import describe_urdf, read_urdf


class MockRobot(RobotPlugin):
    """Any URDF robot simulated as ideal hardware (set-points are reached at once)."""

    interface_version = 2
    summary = "any URDF robot without hardware: set-points become its state (like ros2_control's mock)"
    parameters: ClassVar[tuple[ParameterSpec, ...]] = (  # a subclass may keep only some of them
        ParameterSpec("urdf", "", "Path of the robot's URDF file."),
        ParameterSpec("tip_link", "", "Link for Cartesian targets; empty = the URDF's last link."),
        ParameterSpec("held_joints", [""], "Movable joints held while planning (a gripper); [''] = none."),
        ParameterSpec(
            "initial_position_rad",
            [0.0],
            "Start position of every joint in URDF order, rad; [0.0] = zero, moved inside the joint limits.",
        ),
        ParameterSpec("cycle_s", 0.004, "Period of the readings, s.", min_value=0.001, max_value=0.1),
    )

    def configure(self, context: PluginContext) -> None:
        super().configure(context)
        self._description = self._describe(context)
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._running = threading.Event()
        self._positions = self._initial(context)
        self._target: np.ndarray | None = None
        self._speed = np.zeros(len(self._description.active_joints))

    def _describe(self, context: PluginContext) -> RobotDescription:
        p = context.parameters
        path = p["urdf"]
        held = [j for j in p["held_joints"] if j]
        return describe_urdf(read_urdf(path, "mock.urdf"), source=path, tip_link=p["tip_link"], held_joints=held)

    def _initial(self, context: PluginContext) -> np.ndarray:
        """Every joint's start position, rad, in the description's order (active then held)."""
        from sarathi_core.robot.kinematics import Kinematics

        description = self._description
        kinematics = Kinematics(description.urdf, active_joints=description.active_joints)
        given = list(context.parameters.get("initial_position_rad", [0.0]))
        if given == [0.0]:
            q = kinematics.neutral.copy()
            outside = (kinematics.lower_limits_rad > 0) | (kinematics.upper_limits_rad < 0)
            q[outside] = 0.5 * (kinematics.lower_limits_rad + kinematics.upper_limits_rad)[outside]
        elif len(given) == kinematics.dof:
            q = np.asarray(given, dtype=float)
        else:
            raise SarathiError(
                f"initial_position_rad has {len(given)} values for {kinematics.dof} joints",
                code=ErrorCode.INVALID_PARAMETER,
                hint=f"give one value per joint: {', '.join(kinematics.joint_names)}",
            )
        by_name = dict(zip(kinematics.joint_names, q))
        return np.array([by_name[j] for j in description.joint_names], dtype=float)

    def description(self) -> RobotDescription:
        return self._description

    def activate(self) -> None:
        self._running.set()
        self._thread = threading.Thread(target=self._run, name="mock-robot", daemon=True)
        self._thread.start()

    def deactivate(self) -> None:
        self._running.clear()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None

    def shutdown(self) -> None:
        self.deactivate()

    def _run(self) -> None:
        cycle = float(self.context.parameters["cycle_s"])
        next_s = time.monotonic()
        while self._running.is_set():
            self._step(cycle)
            if self.on_reading is not None:
                reading = self.reading()
                if reading is not None:
                    self.on_reading(reading)
            next_s += cycle
            time.sleep(max(0.0, next_s - time.monotonic()))

    def _step(self, cycle_s: float) -> None:
        n = len(self._description.active_joints)
        with self._lock:
            if self._target is None:
                return
            q = self._positions[:n]
            step = np.clip(self._target - q, -self._speed * cycle_s, self._speed * cycle_s)
            q += step
            if np.allclose(q, self._target, atol=1e-12):
                q[:] = self._target
                self._target = None

    def reading(self) -> RobotReading | None:
        n = len(self._description.active_joints)
        with self._lock:
            positions = self._positions.copy()
            moving = self._target is not None
        return RobotReading(time.time(), time.monotonic(), positions, positions[:n].copy(), moving)

    def link_error(self) -> str:
        return "" if self._running.is_set() else "not active"

    def goto_position(self, target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> None:
        target = np.asarray(target, dtype=float)
        with self._lock:
            distance = np.abs(target - self._positions[: len(target)])
            duration = float(np.max(distance / np.maximum(np.asarray(velocity, dtype=float), 1e-9), initial=0.0))
            self._speed = distance / duration if duration > 0 else np.zeros(len(target))
            self._target = target.copy() if duration > 0 else None

    def stream(self, positions: np.ndarray) -> None:
        with self._lock:
            self._target = None
            self._positions[: len(positions)] = positions

    def move_passive(self, target: np.ndarray) -> None:
        n = len(self._description.active_joints)
        target = np.asarray(target, dtype=float)
        if len(target) != len(self._description.passive_joints):
            raise SarathiError(
                f"{len(target)} values for {len(self._description.passive_joints)} held joints",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint=f"held joints: {', '.join(self._description.passive_joints) or 'none'}",
            )
        with self._lock:
            self._positions[n:] = target

    def stop(self) -> None:
        with self._lock:
            self._target = None

    def reset(self) -> None:
        """Nothing to clear: a mock robot has no server-side error."""
