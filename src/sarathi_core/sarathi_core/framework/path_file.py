"""A joint-space path from a YAML file (``joint_names``, ``points``), for the CLI and the plots."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import yaml

from sarathi_core.framework.errors import ErrorCode, SarathiError


def read_path_file(path: str | pathlib.Path) -> tuple[list[str], np.ndarray]:
    """The joint names and waypoints, shape (n, dof), rad, of a YAML path file::

        joint_names: [a1, a2, a3, a4, a5, a6]
        points:                 # two or more, one value per joint name, rad
          - [0.0, -1.57, 1.57, 0.0, 1.57, 0.0]
          - [0.5, -1.2, 1.4, 0.3, 1.0, -0.4]

    Raises:
        SarathiError: INVALID_REQUEST for a file that cannot be read or is not such a mapping,
            INVALID_JOINT_VALUES for a point of the wrong length or with a value that is not a
            finite number.
    """
    example = "joint_names: [a1, a2, ...] and points: [[...], [...], ...] (rad, one value per joint)"
    try:
        data = yaml.safe_load(pathlib.Path(path).read_text())
    except OSError as exc:
        raise SarathiError(
            f"cannot read the path file {path}: {exc.strerror or exc}",
            code=ErrorCode.INVALID_REQUEST,
            hint="give the path of an existing YAML file",
        ) from exc
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise SarathiError(
            f"the path file {path} is not valid YAML{where}",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"the file holds {example}",
        ) from exc
    if not isinstance(data, dict) or not {"joint_names", "points"} <= data.keys():
        raise SarathiError(
            f"the path file {path} has no joint_names and points",
            code=ErrorCode.INVALID_REQUEST,
            hint=f"the file holds {example}",
        )
    names, points = data["joint_names"], data["points"]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise SarathiError(
            f"joint_names in {path} is not a list of names",
            code=ErrorCode.INVALID_JOINT_NAMES,
            hint="give the path's joint names, e.g. joint_names: [a1, a2, a3]",
        )
    if not isinstance(points, list) or len(points) < 2:
        raise SarathiError(
            f"points in {path} is not a list of two or more points",
            code=ErrorCode.INVALID_REQUEST,
            hint="give the start and every waypoint to the goal, e.g. points: [[...], [...]]",
        )
    for index, point in enumerate(points):
        if (
            not isinstance(point, list)
            or len(point) != len(names)
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in point)
        ):
            raise SarathiError(
                f"point {index + 1} in {path} is not {len(names)} finite numbers: {point!r}",
                code=ErrorCode.INVALID_JOINT_VALUES,
                hint=f"give one value per joint name ({', '.join(names)}), in radians",
            )
    return names, np.array(points, dtype=float)
