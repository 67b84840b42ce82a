"""A `RobotDescription` from any URDF: movable joints, root link, links (pure, no ROS)."""

from __future__ import annotations

import pathlib
import xml.etree.ElementTree as ElementTree
from collections.abc import Sequence

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.interface import RobotDescription


def _root(urdf: str) -> ElementTree.Element:
    try:
        return ElementTree.fromstring(urdf)
    except ElementTree.ParseError as exc:
        raise SarathiError(
            f"the URDF is not valid XML: {exc}", hint="check the file", code=ErrorCode.INVALID_REQUEST
        ) from exc


def movable_joints(urdf: str) -> tuple[tuple[str, ...], str]:
    """(non-fixed, non-mimic joint names in document order, root link) of a URDF text."""
    root = _root(urdf)
    top = root.findall("joint")  # not the <joint> of <transmission> or <gazebo> blocks
    joints = tuple(
        j.get("name", "")
        for j in top
        if j.get("type") not in ("fixed", "floating", "planar") and j.find("mimic") is None
    )
    children = {child.get("link") for j in top if (child := j.find("child")) is not None}
    links = [link.get("name", "") for link in root.findall("link")]
    base = next((name for name in links if name not in children), links[0] if links else "base_link")
    return joints, base


def read_urdf(path: str, parameter: str) -> str:
    """The text of the URDF file `path`; `parameter` names the setting the hints point at."""
    if not path:
        raise SarathiError(
            "the robot plugin needs a URDF",
            code=ErrorCode.INVALID_PARAMETER,
            hint=f"set the robot's `{parameter}` parameter to the file's path",
        )
    try:
        return pathlib.Path(path).expanduser().read_text()
    except OSError as exc:
        raise SarathiError(
            f"cannot read the URDF {path}: {exc.strerror}",
            code=ErrorCode.INVALID_PARAMETER,
            hint=f"set `{parameter}` to an existing URDF file",
        ) from exc


def describe_urdf(
    urdf: str, *, source: str = "the URDF", tip_link: str = "", held_joints: Sequence[str] = ()
) -> RobotDescription:
    """A description of the robot in `urdf`: every movable joint active except `held_joints`.

    Args:
        urdf: the URDF text.
        source: what to call it in errors (e.g. its path).
        tip_link: link of Cartesian targets; "" = the URDF's last link.
        held_joints: movable joints held while planning (a gripper), in their URDF order.
    """
    joints, base = movable_joints(urdf)
    if not joints:
        raise SarathiError(
            f"{source} has no movable joints", code=ErrorCode.INVALID_PARAMETER, hint="give the URDF of an arm"
        )
    unknown = [j for j in held_joints if j not in joints]
    if unknown:
        raise SarathiError(
            f"{source} has no movable joint {', '.join(map(repr, unknown))}",
            code=ErrorCode.INVALID_JOINT_NAMES,
            hint=f"movable joints: {', '.join(joints)}",
        )
    root = _root(urdf)
    links = [link.get("name", "") for link in root.findall("link")]
    tip = tip_link or links[-1]
    if tip not in links:
        raise SarathiError(
            f"{source} has no link '{tip}'", code=ErrorCode.INVALID_LINK_NAME, hint=f"links: {', '.join(links)}"
        )
    held = set(held_joints)
    return RobotDescription(
        root.get("name", "robot"),
        urdf,
        tuple(j for j in joints if j not in held),
        tuple(j for j in joints if j in held),
        tip,
        base,
    )
