"""The Franka Emika Panda without hardware: `Panda`, a `MockRobot` on example-robot-data's URDF.

The arm group is ``panda_joint1`` .. ``panda_joint7`` (planned and moved); the gripper's
``panda_finger_joint1`` is held while planning (``panda_finger_joint2`` mimics it, so it
has no coordinate of its own). Cartesian targets are for ``panda_hand_tcp``, 0.1034 m
beyond the hand's flange, in the frame of ``panda_link0``.

The URDF is example-robot-data's ``panda_collision.urdf``: the same joints, links and
limits as its ``panda.urdf``, with collision geometry made of spheres and cylinders
(which the collision checker tests exactly) instead of meshes. Its ``package://`` mesh
paths are made absolute ``file://`` paths, so RViz finds the visual meshes without a
ROS package path.
"""

from __future__ import annotations

import importlib.metadata
import pathlib

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.plugins import PluginContext
from sarathi_core.robot.interface import RobotDescription
from sarathi_core.robot.mock import MockRobot
from sarathi_core.robot.urdf import describe_urdf

#: where the URDF lies inside the example-robot-data distribution
URDF_IN_DISTRIBUTION = "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda_collision.urdf"
PACKAGE_URI = "package://example-robot-data/robots/panda_description/"
ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
HELD_JOINTS = ("panda_finger_joint1",)
TIP_LINK = "panda_hand_tcp"
#: Franka's "ready" pose (the SRDF's default state), rad, and the gripper half open, m
READY_RAD = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)
FINGER_OPEN_M = 0.035


def urdf_path() -> pathlib.Path:
    """The Panda's URDF file in the installed example-robot-data.

    Raises:
        SarathiError: example-robot-data is not installed, or holds no Panda.
    """
    try:
        path = pathlib.Path(
            str(importlib.metadata.distribution("example-robot-data").locate_file(URDF_IN_DISTRIBUTION))
        )
    except importlib.metadata.PackageNotFoundError as exc:
        raise SarathiError(
            "the Panda's URDF comes from example-robot-data, which is not installed",
            code=ErrorCode.INVALID_PARAMETER,
            hint="pip install example-robot-data (Sarathi's requirements.lock pins it)",
        ) from exc
    if not path.is_file():
        raise SarathiError(
            f"example-robot-data has no {URDF_IN_DISTRIBUTION}",
            code=ErrorCode.INVALID_PARAMETER,
            hint="install the example-robot-data version of requirements.lock",
        )
    return path


def panda_urdf() -> str:
    """The Panda's URDF text, its mesh paths absolute (``file://``)."""
    path = urdf_path()
    return path.read_text().replace(PACKAGE_URI, path.parents[1].as_uri() + "/")


class Panda(MockRobot):
    """The Franka Emika Panda arm with its gripper held, simulated as ideal hardware."""

    summary = "Franka Emika Panda (example-robot-data's URDF) without hardware: set-points become its state"
    parameters = (
        ParameterSpec(
            "initial_position_rad",
            [*READY_RAD, FINGER_OPEN_M],
            "Start position: panda_joint1..7 in rad, then panda_finger_joint1 in m; default Franka's "
            "ready pose, the gripper half open.",
        ),
        *(spec for spec in MockRobot.parameters if spec.name == "cycle_s"),
    )

    def _describe(self, context: PluginContext) -> RobotDescription:
        description = describe_urdf(panda_urdf(), source=str(urdf_path()), tip_link=TIP_LINK, held_joints=HELD_JOINTS)
        if description.active_joints != ARM_JOINTS:  # another example-robot-data's Panda
            raise SarathiError(
                f"the Panda URDF's arm joints are {', '.join(description.active_joints)}",
                code=ErrorCode.INVALID_PARAMETER,
                hint=f"expected {', '.join(ARM_JOINTS)}: install the example-robot-data version of requirements.lock",
            )
        return description
