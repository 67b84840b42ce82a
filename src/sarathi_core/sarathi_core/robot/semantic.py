"""Joint groups as SRDF: which joints are planned and which are held (pure, no ROS).

The robot component publishes them on ``/robot_description_semantic`` (std_msgs/String,
transient local) beside the URDF, as MoveIt's robot_state_publisher setups do. Sarathi
writes two groups: the planning group (the description's active joints, in order) and,
when the robot has any, the gripper group (the held joints). A URDF published without
an SRDF (any other robot driver) counts as every movable joint active.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ElementTree
from xml.sax.saxutils import quoteattr

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.interface import RobotDescription
from sarathi_core.robot.urdf import movable_joints

ARM_GROUP = "arm"
GRIPPER_GROUP = "gripper"


@dataclasses.dataclass(frozen=True)
class JointGroups:
    """The planned and the held joints of one robot.

    Attributes:
        robot: the robot's name (the URDF's and the SRDF's ``<robot name>``).
        active: the planning group's joints, in order.
        held: joints held at their current values while planning (a gripper), in order.
    """

    robot: str
    active: tuple[str, ...]
    held: tuple[str, ...] = ()


def to_srdf(description: RobotDescription) -> str:
    """The SRDF text of `description`'s joint groups."""

    def group(name: str, joints: tuple[str, ...]) -> str:
        inner = "".join(f"<joint name={quoteattr(j)}/>" for j in joints)
        return f"  <group name={quoteattr(name)}>{inner}</group>\n"

    body = group(ARM_GROUP, description.active_joints)
    if description.passive_joints:
        body += group(GRIPPER_GROUP, description.passive_joints)
    return f'<?xml version="1.0"?>\n<robot name={quoteattr(description.name)}>\n{body}</robot>\n'


def parse_srdf(srdf: str) -> JointGroups:
    """The joint groups of an SRDF written by `to_srdf` (or any with an ``arm`` group)."""
    try:
        root = ElementTree.fromstring(srdf)
    except ElementTree.ParseError as exc:
        raise SarathiError(
            f"the SRDF is not valid XML: {exc}",
            code=ErrorCode.INVALID_REQUEST,
            hint="publish the SRDF of the robot plugin's description",
        ) from exc
    groups = {g.get("name"): tuple(j.get("name", "") for j in g.findall("joint")) for g in root.findall("group")}
    if ARM_GROUP not in groups:
        raise SarathiError(
            f"the SRDF of '{root.get('name')}' has no group '{ARM_GROUP}'",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"name the planning group '{ARM_GROUP}' (groups: {', '.join(map(str, groups))})",
        )
    return JointGroups(root.get("name", ""), groups[ARM_GROUP], groups.get(GRIPPER_GROUP, ()))


def groups_for(urdf: str, srdf: str | None) -> JointGroups:
    """The joint groups of the robot in `urdf`: from `srdf` when it describes that robot, else
    every movable joint active (a URDF from a driver that publishes no SRDF)."""
    joints, _ = movable_joints(urdf)
    name = ElementTree.fromstring(urdf).get("name", "")
    if srdf:
        groups = parse_srdf(srdf)
        if groups.robot == name and set(groups.active + groups.held) <= set(joints):
            return groups
    return JointGroups(name, joints)
