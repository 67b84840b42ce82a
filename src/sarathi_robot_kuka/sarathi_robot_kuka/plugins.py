"""Robot plugins of the lab's arm server: the KUKA KR5 sixx R850 with a Schunk SDH hand, and
any URDF arm behind the same server (the simulator serves any URDF).

Both speak the arm-server protocol (`sarathi_robot_kuka.protocol`, docs/robots/kuka-protocol.md)
over UDP; the KUKA plugin also talks to the hand server and presents arm + hand as one
13-DOF chain, 6 active and 7 held joints (thesis 5.5.1). What is generic (a description
from a URDF, the plugin interface) comes from `sarathi_core.robot`.
"""

from __future__ import annotations

import sys
import time
from typing import ClassVar

import numpy as np

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import PluginContext
from sarathi_core.robot.interface import RobotDescription, RobotPlugin, RobotReading
from sarathi_core.robot.urdf import describe_urdf, read_urdf
from sarathi_robot_kuka import description as kuka
from sarathi_robot_kuka.links import ArmLink, HandLink
from sarathi_robot_kuka.protocol import ArmState

_LINK_HINT = (
    "start the simulator (config/sim.yaml starts it with the system) or the real arm server, "
    "check the robot's host_name and host_port, then './sarathi reset --robot' (service /sarathi/robot/reset)"
)


class UdpArmRobot(RobotPlugin):
    """Shared part of the plugins: the arm server link."""

    interface_version = 2
    parameters: ClassVar[tuple[ParameterSpec, ...]] = (
        ParameterSpec(
            "link_timeout_s",
            0.5,
            "Silence after which the arm link counts as lost, s (the "
            "simulator on a loaded machine went silent for 0.25 s; a real KR C4 stops the arm itself).",
            min_value=0.005,
            max_value=5.0,
        ),
        ParameterSpec(
            "connect_timeout_s", 3.0, "How long activation waits for the servers, s.", min_value=0.1, max_value=60.0
        ),
    )

    def configure(self, context: PluginContext) -> None:
        super().configure(context)
        self._description = self._describe(context)
        self._arm: ArmLink | None = None
        self._hand: HandLink | None = None

    def _describe(self, context: PluginContext) -> RobotDescription:
        raise NotImplementedError

    def description(self) -> RobotDescription:
        return self._description

    def activate(self) -> None:
        p = self.context.parameters
        host, port = p["host_name"], p["host_port"]
        # the reply thread must get the GIL within a fraction of the 4 ms cycle (default 5 ms)
        sys.setswitchinterval(min(sys.getswitchinterval(), 0.0005))
        self._arm = ArmLink(
            host, port, len(self._description.active_joints), timeout_s=p["link_timeout_s"], on_state=self._on_arm_state
        )
        if not self._arm.wait_alive(p["connect_timeout_s"]):
            self.deactivate()
            raise SarathiError(
                f"no arm server answers at {host}:{port} (waited {p['connect_timeout_s']} s)",
                hint=_LINK_HINT,
                code=ErrorCode.COMMUNICATION_LOST,
            )

    def deactivate(self) -> None:
        for link in (self._arm, self._hand):
            if link is not None:
                link.close()
        self._arm = self._hand = None

    def shutdown(self) -> None:
        self.deactivate()

    def _link(self) -> ArmLink:
        if self._arm is None:
            raise SarathiError(
                "the robot is not connected", hint="activate the robot component", code=ErrorCode.NOT_READY
            )
        return self._arm

    def _passive(self) -> np.ndarray:
        return np.zeros(0)

    def _reading(self, state: ArmState, received_s: float) -> RobotReading:
        positions = np.concatenate([np.asarray(state.position), self._passive()])
        return RobotReading(
            state.stamp_s,
            received_s,
            positions,
            np.asarray(state.setpoint),
            state.moving,
            state.error,
            np.asarray(state.torque) if state.torque else None,
        )

    def _on_arm_state(self, state: ArmState, received_s: float) -> None:
        if self.on_reading is not None:
            self.on_reading(self._reading(state, received_s))

    def reading(self) -> RobotReading | None:
        if self._arm is None:
            return None
        state, received = self._arm.state
        return None if state is None else self._reading(state, received)

    def link_error(self) -> str:
        if self._arm is None:
            return "not connected"
        return self._arm.error()

    def goto_position(self, target: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> None:
        self._link().ptp(target, velocity, acceleration)

    def stream(self, positions: np.ndarray) -> None:
        self._link().stream(positions)

    def move_passive(self, target: np.ndarray) -> None:
        if len(target):
            raise SarathiError(
                f"{self._description.name} has no passive joints",
                code=ErrorCode.INVALID_JOINT_NAMES,
                hint="give only active joints",
            )

    def stop(self) -> None:
        self._link().stop()

    def reset(self) -> None:
        link = self._link()
        link.reset()
        deadline = time.monotonic() + 1.0
        while link.error() and time.monotonic() < deadline:
            time.sleep(0.02)


class KukaKr5Sdh(UdpArmRobot):
    """KUKA KR5 sixx R850 + Schunk SDH: arm server and hand server, one 13-DOF chain."""

    summary = "KUKA KR5 sixx R850 with Schunk SDH hand over UDP (arm + hand servers)"
    parameters = UdpArmRobot.parameters + (
        ParameterSpec("hand_port", 49153, "UDP port of the hand server (same host).", min_value=1, max_value=65535),
    )

    def _describe(self, context: PluginContext) -> RobotDescription:
        urdf = kuka.urdf_path().read_text()
        return RobotDescription(
            "kr5_sixx_r850_sdh", urdf, tuple(kuka.ACTIVE_JOINTS), tuple(kuka.PASSIVE_JOINTS), "tcp", "base_link"
        )

    def activate(self) -> None:
        super().activate()
        p = self.context.parameters
        self._hand = HandLink(p["host_name"], p["hand_port"], len(self._description.passive_joints))
        deadline = time.monotonic() + p["connect_timeout_s"]
        while self._hand.positions[0] is None and time.monotonic() < deadline:
            time.sleep(0.02)
        if self._hand.positions[0] is None:
            self.deactivate()
            raise SarathiError(
                f"no hand server answers at {p['host_name']}:{p['hand_port']}",
                hint=_LINK_HINT.replace("host_port", "kuka_kr5_sdh.hand_port"),
                code=ErrorCode.COMMUNICATION_LOST,
            )

    def _passive(self) -> np.ndarray:
        if self._hand is None:
            return np.zeros(len(self._description.passive_joints))
        positions, _ = self._hand.positions
        return positions if positions is not None else np.zeros(len(self._description.passive_joints))

    def link_error(self) -> str:
        error = super().link_error()
        if not error and self._hand is not None:
            error = self._hand.error()
        return error

    def move_passive(self, target: np.ndarray) -> None:
        if self._hand is None:
            raise SarathiError(
                "the hand is not connected", hint="activate the robot component", code=ErrorCode.NOT_READY
            )
        self._hand.move(np.asarray(target, dtype=float))

    def stop(self) -> None:
        super().stop()
        if self._hand is not None:
            self._hand.stop()


class UrdfGeneric(UdpArmRobot):
    """Any robot from a URDF, every movable joint active, over the arm-server protocol."""

    summary = "any URDF arm over the arm-server protocol (every movable joint active)"
    parameters = UdpArmRobot.parameters + (
        ParameterSpec("urdf", "", "Path of the robot's URDF file."),
        ParameterSpec("tip_link", "", "Link for Cartesian targets; empty = the last link."),
    )

    def _describe(self, context: PluginContext) -> RobotDescription:
        path = context.parameters["urdf"]
        return describe_urdf(read_urdf(path, "urdf_generic.urdf"), source=path, tip_link=context.parameters["tip_link"])
