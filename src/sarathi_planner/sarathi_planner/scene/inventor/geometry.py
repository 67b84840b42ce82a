"""Inventor geometry: 4x4 matrices for Inventor's transforms, and parts under an affine matrix.

Matrices act on column vectors (translation in the last column, metres); angles in
radians. Pure numpy, no Inventor syntax.
"""

from __future__ import annotations

import math

import numpy as np

from sarathi_planner.scene.model import Part, Shape

#: Sarathi's cylinder axis (z) onto Inventor's (y): a -90 degree turn about x, exact.
CYLINDER_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def translation_matrix(xyz) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = xyz
    return m


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """4x4 rotation by `angle` (rad) about `axis` (any length; zero: identity, as Inventor)."""
    axis = np.asarray(axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    m = np.eye(4)
    if norm == 0.0:
        return m
    k = axis / norm
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    m[:3, :3] = np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * skew @ skew
    return m


def scale_matrix(factors) -> np.ndarray:
    return np.diag([*map(float, factors), 1.0])


def orthogonal_columns(a: np.ndarray, pairs: tuple[tuple[int, int], ...]) -> bool:
    norms = np.linalg.norm(a, axis=0)
    return all(abs(float(a[:, i] @ a[:, j])) <= 1e-9 * norms[i] * norms[j] for i, j in pairs)


def rotation_of(a: np.ndarray, flip_column: int) -> np.ndarray:
    """The rotation of orthogonal columns `a` (normalised); a mirror flips `flip_column`."""
    r = a / np.linalg.norm(a, axis=0)
    if np.linalg.det(r) < 0:
        r[:, flip_column] = -r[:, flip_column]
    return r


def pose_matrix(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = translation
    return pose


BOX_TRIANGLES = np.array(
    [
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ]
)


def mesh_part(vertices_local_m: np.ndarray, triangles: np.ndarray, matrix: np.ndarray) -> Part:
    """A mesh under any affine `matrix`: vertices carry its linear part, the pose its translation."""
    linear = matrix[:3, :3]
    vertices = vertices_local_m @ linear.T
    if np.linalg.det(linear) < 0:
        triangles = triangles[:, ::-1]
    return Part(Shape.mesh(vertices, np.ascontiguousarray(triangles)), pose_matrix(np.eye(3), matrix[:3, 3]))
