"""The KUKA KR 5 sixx R850 + Schunk SDH description: where its URDF is, its joints.

Joint values follow the URDF, which is written so that a URDF joint value equals
the KUKA axis value (see the comment at the top of the URDF): KUKA's limits and
home position apply unchanged. SI units: radians.
"""

from __future__ import annotations

import math
import pathlib

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError

ROBOT_NAME = "kr5_sixx_r850_sdh"
BASE_FRAME = "base_link"
TIP_LINK = "tcp"

#: the arm's joints, used for planning and motion, in order
ACTIVE_JOINTS: tuple[str, ...] = ("a1", "a2", "a3", "a4", "a5", "a6")
#: the hand's joints, held during planning but checked for collision, in order
#: (the mimic joint ``sdh_knuckle_mirror`` follows ``sdh_knuckle`` and is not listed)
PASSIVE_JOINTS: tuple[str, ...] = (
    "sdh_knuckle",
    "sdh_finger1_proximal",
    "sdh_finger1_distal",
    "sdh_finger2_proximal",
    "sdh_finger2_distal",
    "sdh_thumb_proximal",
    "sdh_thumb_distal",
)
JOINT_NAMES: tuple[str, ...] = ACTIVE_JOINTS + PASSIVE_JOINTS

#: KUKA's home [0, -90, 90, 0, 90, 0] deg (flange pointing down), hand open and
#: straight; every joint of JOINT_NAMES, rad
HOME_RAD: tuple[float, ...] = tuple(math.radians(d) for d in (0.0, -90.0, 90.0, 0.0, 90.0, 0.0)) + (0.0,) * 7


def urdf_dir() -> pathlib.Path:
    """The package's ``urdf/`` directory (the source tree: colcon installs with symlinks)."""
    return pathlib.Path(__file__).resolve().parents[1] / "urdf"


def urdf_path(name: str = ROBOT_NAME) -> pathlib.Path:
    """Path of the URDF ``<name>.urdf`` shipped with this package.

    Raises:
        InvalidRequestError: no such URDF (the hint lists the available ones).
    """
    path = urdf_dir() / f"{name}.urdf"
    if not path.is_file():
        available = sorted(p.stem for p in urdf_dir().glob("*.urdf"))
        raise InvalidRequestError(
            f"no URDF named '{name}' in {urdf_dir()}",
            hint=f"available: {', '.join(available) or 'none'}",
            code=ErrorCode.INVALID_REQUEST,
        )
    return path
