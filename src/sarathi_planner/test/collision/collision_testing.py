"""Shared scenes and checkers for the collision tests (imported by name: not conftest.py,
of which there are several): the KR5 sixx R850 + SDH in the
thesis's appendix B scene."""

from __future__ import annotations

import logging

import numpy as np

from sarathi_planner.collision.checker import CollisionChecker
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path

#: every joint of the KR5 + SDH model: arm at zero, hand open and straight
Q_HELD = np.zeros(13)


def pose(translation, rotation=None) -> np.ndarray:
    """4x4 transform from a translation (m) and a 3x3 rotation (default identity)."""
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def rot_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def appendix_b_scene() -> Scene:
    """Table 1.2 x 1.2 x 0.01 m (top at z = 0), a 0.12 m cube on it, a cylinder r 0.12 m,
    h 0.2 m lying along world y at (0.15, 0.15, 0.5); the robot base at (-0.1, 0.085, 0)."""
    return Scene(
        obstacles=(
            Obstacle("table", (Part(Shape.box(1.2, 1.2, 0.01), pose([0.0, 0.0, -0.005])),)),
            Obstacle("box", (Part(Shape.box(0.12, 0.12, 0.12), pose([0.15, 0.15, 0.06])),)),
            Obstacle("cylinder", (Part(Shape.cylinder(0.12, 0.2), pose([0.15, 0.15, 0.5], rot_x(np.pi / 2))),)),
        ),
        robot_pose=pose([-0.1, 0.085, 0.0]),
    )


def make_checker(scene: Scene, q_held: np.ndarray = Q_HELD, **kwargs) -> CollisionChecker:
    logging.getLogger("sarathi_planner.collision").setLevel(logging.ERROR)
    return CollisionChecker(str(urdf_path()), None, scene, q_held, ACTIVE_JOINTS, **kwargs)
