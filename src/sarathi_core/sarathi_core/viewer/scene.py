"""The planning scene as the viewer draws it: each obstacle part a triangle mesh in the robot's base frame.

Pure Python (numpy; no ROS). Takes the client library's `Obstacle` values (what
`Sarathi.get_scene` returns: every part posed in the base frame). Obstacles the planner
checks are drawn nearly opaque, display-only ones (``visual_only``) translucent.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

import numpy as np

from sarathi_core.robot.poses import quaternion_to_matrix
from sarathi_core.viewer.robot import primitive_mesh

#: colour of an obstacle, RGB 0..255, and its opacity (checked; display only)
OBSTACLE_RGB = (95, 125, 175)
OBSTACLE_OPACITY = 0.85
DISPLAY_ONLY_OPACITY = 0.3


@dataclasses.dataclass(frozen=True, eq=False)
class SceneMesh:
    """One part of an obstacle: vertices (v, 3), m, in the base frame; faces (f, 3)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    rgb: tuple[int, int, int]
    opacity: float


def scene_meshes(obstacles: Iterable[Any]) -> list[SceneMesh]:
    """A `SceneMesh` per part of each obstacle (``id`` then ``id/<k>`` for its k-th part after the first)."""
    out = []
    for obstacle in obstacles:
        opacity = DISPLAY_ONLY_OPACITY if obstacle.visual_only else OBSTACLE_OPACITY
        for k, part in enumerate(obstacle.parts):
            if part.kind == "mesh":
                vertices = np.asarray(part.vertices, dtype=float).reshape(-1, 3)
                faces = np.asarray(part.triangles, dtype=np.int64).reshape(-1, 3)
                if not len(vertices) or not len(faces):
                    continue
            else:
                vertices, faces = primitive_mesh(part.kind, part.dimensions)
            placed = vertices @ quaternion_to_matrix(*(float(v) for v in part.quat_xyzw)).T + np.asarray(
                part.xyz, dtype=float
            )
            name = obstacle.id if k == 0 else f"{obstacle.id}/{k}"
            out.append(SceneMesh(name, placed, faces, OBSTACLE_RGB, opacity))
    return out
