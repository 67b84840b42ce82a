"""The robot and scene geometry in the form the collision checker works with. Pure Python.

Two views of the same geometry are built here:

* the *exact* one: a Pinocchio `GeometryModel` with the URDF's collision elements
  (coal primitives or meshes) and the scene's obstacles as coal shapes, placed in
  the robot's base frame (Pinocchio's root);
* the *broad-phase* one: every piece of geometry as a `Solid`, a convex shape
  given by a centre, three axes and a few radii, attached to a *rigid group*, and
  a batched forward kinematics (`RobotModel.frames`) that places every group for
  many configurations at once with a handful of numpy calls.

Rigid groups: the passive joints are held, so every link is rigidly attached to
the nearest active joint above it (group ``k + 1`` for the k-th active joint) or to
the root (group 0: the base and every obstacle). Only the active joints move a
group. Group frames are *canonical*: their z axis is the joint axis, so one
formula (a rotation about z, or a shift along z) serves every joint.

A `Solid` is the Minkowski sum of a box (half extents ``e`` along its axes), a disc
of radius ``disc_radius`` in the plane of its first two axes and a ball of radius
``round_radius``: a box is (e, 0, 0), a cylinder along a3 is ((0, 0, h), R, 0), a
sphere ((0, 0, 0), 0, r). Its support function, its point distance and its
inside test are cheap closed forms (see `broadphase`). Geometry that is none of
these (a mesh, a convex hull) is represented by its local bounding box and marked
``solid=False``: it can prove a pair free, never in collision.

Units: metres, radians. Poses are 4x4 homogeneous transforms.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import pathlib
from collections.abc import Sequence

import coal
import numpy as np
import pinocchio as pin

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError
from sarathi_planner.scene.model import Scene, Shape, ShapeKind

logger = logging.getLogger(__name__)

#: number of rows of a group frame in `RobotModel.frames`: R row-major (9), t (3), 1
FRAME_ROWS = 13
_TWO_PI = 2.0 * math.pi


@dataclasses.dataclass(frozen=True)
class Solid:
    """One convex piece of geometry, in its rigid group's frame.

    Attributes:
        name: the geometry object's name (e.g. ``link_4_0``; an obstacle part: ``id/k``).
        owner: the link it belongs to, or the obstacle's id.
        group: its rigid group (0: root, static; k + 1: moved by the k-th active joint).
        centre: centre in the group frame, shape (3,), m.
        axes: its axes a1, a2, a3 as the columns of a rotation, in the group frame, shape (3, 3).
        half_extents: box half extents along a1, a2, a3, shape (3,), m.
        disc_radius: radius of the disc swept in the a1-a2 plane, m.
        round_radius: radius of the ball swept around the rest, m.
        solid: True if the shape is exactly the geometry (primitives); False if it
            only bounds it (a mesh's bounding box).
        geometry_index: index of the geometry object in the exact `GeometryModel`.
    """

    name: str
    owner: str
    group: int
    centre: np.ndarray
    axes: np.ndarray
    half_extents: np.ndarray
    disc_radius: float
    round_radius: float
    solid: bool
    geometry_index: int

    @property
    def bounding_radius(self) -> float:
        """Largest distance from the centre to a point of the shape, m."""
        e1, e2, e3 = (float(x) for x in self.half_extents)
        return math.hypot(math.hypot(e1, e2) + self.disc_radius, e3) + self.round_radius

    def points(self, count: int = 24) -> np.ndarray:
        """Points whose convex hull, swept by the round radius, contains the shape:
        box corners and disc rims, in the group frame, shape (k, 3)."""
        e = self.half_extents
        corners = np.array([[sx * e[0], sy * e[1], sz * e[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        if self.disc_radius > 0.0:
            # a polygon circumscribing the disc
            angles = np.linspace(0.0, 2.0 * math.pi, count, endpoint=False)
            radius = self.disc_radius / math.cos(math.pi / count)
            ring = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(count)], axis=1)
            corners = (corners[:, None, :] + ring[None, :, :]).reshape(-1, 3)
        return self.centre + corners @ self.axes.T


@dataclasses.dataclass(frozen=True)
class ChainJoint:
    """One active joint of the batched kinematics.

    Attributes:
        name: joint name.
        parent_group: the group it is attached to.
        fixed: transform from the parent group's canonical frame to this joint's
            canonical frame at joint value 0, 4x4.
        prismatic: a shift along z (else a rotation about z).
        lower, upper: position limits, rad (m).
    """

    name: str
    parent_group: int
    fixed: np.ndarray
    prismatic: bool
    lower: float
    upper: float


def _se3(matrix: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(matrix, dtype=float))


def _axis_frame(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is ``axis`` (unit); a signed permutation if it is a coordinate axis."""
    axis = axis / np.linalg.norm(axis)
    k = int(np.argmax(np.abs(axis)))
    if abs(abs(axis[k]) - 1.0) < 1e-12:
        sign = math.copysign(1.0, axis[k])
        # cyclic permutation putting axis k last, then flip two columns to keep det +1
        order = [(k + 1) % 3, (k + 2) % 3, k]
        rot = np.zeros((3, 3))
        for col, row in enumerate(order):
            rot[row, col] = 1.0
        if sign < 0:
            rot[:, 2] *= -1.0
            rot[:, 1] *= -1.0
        return rot
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    y = np.cross(axis, x)
    return np.stack([x, y, axis], axis=1)


def _shape_solid(geometry: coal.CollisionGeometry) -> tuple[np.ndarray, np.ndarray, float, float, bool]:
    """Centre offset and half extents in the shape's frame, disc and round radii, solid flag."""
    if isinstance(geometry, coal.Box):
        return np.zeros(3), np.array(geometry.halfSide, dtype=float), 0.0, 0.0, True
    if isinstance(geometry, coal.Cylinder):
        return np.zeros(3), np.array([0.0, 0.0, geometry.halfLength]), float(geometry.radius), 0.0, True
    if isinstance(geometry, coal.Sphere):
        return np.zeros(3), np.zeros(3), 0.0, float(geometry.radius), True
    if isinstance(geometry, coal.Capsule):
        return np.zeros(3), np.array([0.0, 0.0, geometry.halfLength]), 0.0, float(geometry.radius), True
    # anything else (meshes, convex hulls, cones, ellipsoids): its local bounding box, not solid
    geometry.computeLocalAABB()
    box = geometry.aabb_local
    low, high = np.array(box.min_, dtype=float), np.array(box.max_, dtype=float)
    if not (np.isfinite(low).all() and np.isfinite(high).all()):
        raise InvalidRequestError(
            f"a collision shape of type {type(geometry).__name__} is unbounded",
            hint="use boxes, cylinders, spheres or meshes",
            code=ErrorCode.INVALID_SCENE,
        )
    return (low + high) / 2.0, (high - low) / 2.0, 0.0, 0.0, False


def coal_shape(shape: Shape) -> coal.CollisionGeometry:
    """The coal geometry of a scene shape (full box sides, cylinder radius and full height)."""
    dims = shape.dimensions
    if shape.kind is ShapeKind.BOX:
        return coal.Box(float(dims[0]), float(dims[1]), float(dims[2]))
    if shape.kind is ShapeKind.CYLINDER:
        return coal.Cylinder(float(dims[0]), float(dims[1]))
    if shape.kind is ShapeKind.SPHERE:
        return coal.Sphere(float(dims[0]))
    if shape.kind is ShapeKind.MESH:
        vertices = np.asarray(shape.vertices, dtype=float)
        triangles = np.asarray(shape.triangles, dtype=np.int64)
        mesh = coal.BVHModelOBBRSS()
        mesh.beginModel(len(triangles), len(vertices))
        mesh.addVertices(vertices)
        mesh.addTriangles(triangles)
        mesh.endModel()
        return mesh
    raise InvalidRequestError(f"unknown shape kind {shape.kind}", code=ErrorCode.INVALID_SCENE)


def _check_shape(obstacle_id: str, shape: Shape) -> None:
    dims = np.asarray(shape.dimensions, dtype=float)
    wanted = {ShapeKind.BOX: 3, ShapeKind.CYLINDER: 2, ShapeKind.SPHERE: 1, ShapeKind.MESH: 0}[shape.kind]
    bad = dims.shape != (wanted,) or not np.isfinite(dims).all() or (dims <= 0.0).any()
    if shape.kind is ShapeKind.MESH:
        v, t = shape.vertices, shape.triangles
        if v is None or t is None:
            bad = True
        else:
            bad = bad or v.ndim != 2 or v.shape[1] != 3 or t.ndim != 2 or t.shape[1] != 3
            bad = bad or len(t) == 0 or not np.isfinite(v).all() or t.min() < 0 or t.max() >= len(v)
    if bad:
        raise InvalidRequestError(
            f"obstacle '{obstacle_id}' has a malformed {shape.kind.value}: dimensions {tuple(dims.tolist())}",
            hint="box (x, y, z) full sides, cylinder (radius, height), sphere (radius,), all > 0; "
            "a mesh needs vertices (n, 3) and triangles (m, 3) indexing them",
            code=ErrorCode.INVALID_SCENE,
        )


def _check_pose(what: str, pose: object) -> np.ndarray:
    arr = np.asarray(pose, dtype=float)
    if arr.shape != (4, 4) or not np.isfinite(arr).all():
        raise InvalidRequestError(f"{what} is not a finite 4x4 transform", code=ErrorCode.INVALID_SCENE)
    rot = arr[:3, :3]
    if (
        np.abs(rot @ rot.T - np.eye(3)).max() > 1e-6
        or np.linalg.det(rot) < 0.0
        or np.abs(arr[3] - [0, 0, 0, 1]).max() > 0
    ):
        raise InvalidRequestError(
            f"{what} is not a rigid transform",
            hint="[[R, p], [0, 0, 0, 1]] with R a rotation",
            code=ErrorCode.INVALID_SCENE,
        )
    return arr


class RobotModel:
    """The robot's kinematics and collision geometry, plus a scene's obstacles.

    Args:
        urdf: a URDF file path, or the URDF text.
        active_joints: names of the joints that move (the others are held).
        q_held: every joint value of the model (Pinocchio's q, shape (nq,)); the
            passive joints keep these values.
        base_pose: 4x4 transform robot base (URDF root) -> world.
        scene: obstacles (only those with ``check_collision``), world frame.

    Attributes:
        model, geometry_model: Pinocchio's model and the exact geometry (robot
            objects first, then one object per obstacle part).
        solids: every robot geometry object, then every obstacle part, as `Solid`.
        robot_count: the number of robot solids (the first ones).
        chain: the active joints in model order, `ChainJoint`.
        groups: number of rigid groups (1 + number of active joints).
        active_q_indices: index in q of each active joint.
    """

    def __init__(
        self,
        urdf: str | os.PathLike[str],
        active_joints: Sequence[str],
        q_held: np.ndarray,
        base_pose: np.ndarray,
        scene: Scene,
    ) -> None:
        text = str(urdf)
        try:
            if isinstance(urdf, str) and text.lstrip().startswith("<"):
                model = pin.buildModelFromXML(text, mimic=True)
                geometry = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
            else:
                path = pathlib.Path(urdf)
                model = pin.buildModelFromUrdf(str(path), mimic=True)
                geometry = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION, None, [str(path.parent)])
        except (RuntimeError, ValueError, OSError) as exc:
            raise InvalidRequestError(
                f"cannot build the collision model from the URDF: {exc}",
                hint="check that the file exists, is valid URDF and its meshes can be found",
            ) from exc
        self.model = model
        self.geometry_model = geometry
        self.base_pose = _check_pose("the robot's base pose", base_pose)

        q_held = np.asarray(q_held, dtype=float)
        if q_held.shape != (model.nq,) or not np.isfinite(q_held).all():
            raise InvalidRequestError(
                f"the held joint vector has shape {q_held.shape}, expected ({model.nq},) finite values",
                hint="every joint of the model in its order, the passive ones at their current values",
                code=ErrorCode.INVALID_JOINT_VALUES,
            )
        self.q_held = q_held.copy()
        self.q_held.setflags(write=False)

        # ---- the active joints and the rigid groups
        joint_ids = {model.names[j]: j for j in range(1, model.njoints)}
        unknown = [name for name in active_joints if name not in joint_ids]
        if unknown or not active_joints or len(set(active_joints)) != len(active_joints):
            raise InvalidRequestError(
                f"active joints {list(active_joints)} are not distinct joints of the model",
                hint=f"joints: {', '.join(model.names[1:])}",
                code=ErrorCode.INVALID_JOINT_NAMES,
            )
        active_ids = sorted(joint_ids[name] for name in active_joints)
        for j in active_ids:
            joint = model.joints[j]
            if joint.nq != 1 or joint.nv != 1:
                raise InvalidRequestError(
                    f"active joint '{model.names[j]}' has {joint.nq} coordinates ({joint.shortname()})",
                    hint="active joints must be revolute or prismatic, not mimic",
                    code=ErrorCode.INVALID_JOINT_NAMES,
                )
        #: the active joints, in model order (the order of q_active)
        self.active_joints: tuple[str, ...] = tuple(model.names[j] for j in active_ids)
        self.active_q_indices = np.array([model.joints[j].idx_q for j in active_ids], dtype=int)
        self.dof = len(active_ids)
        group_of_joint = [0] * model.njoints
        for j in range(1, model.njoints):
            group_of_joint[j] = active_ids.index(j) + 1 if j in active_ids else group_of_joint[model.parents[j]]
        self.group_of_joint = tuple(group_of_joint)
        self.groups = self.dof + 1

        data = model.createData()
        pin.forwardKinematics(model, data, self.q_held)
        held = [data.oMi[j].copy() for j in range(model.njoints)]
        self._check_rigid(data, active_ids, held)

        # canonical frames K_k = oMi[k] C_k, with C_k's z along the joint axis
        canonical = [pin.SE3.Identity()]
        chain = []
        for k, j in enumerate(active_ids):
            axis, prismatic = self._joint_axis(data, j)
            turn = pin.SE3(_axis_frame(axis), np.zeros(3))
            frame = held[j] * turn
            canonical.append(frame)
            value = float(self.q_held[self.active_q_indices[k]])
            motion = np.eye(4)
            if prismatic:
                motion[2, 3] = value
            else:
                motion[:2, :2] = [[math.cos(value), -math.sin(value)], [math.sin(value), math.cos(value)]]
            parent_group = group_of_joint[model.parents[j]]
            fixed = canonical[parent_group].inverse().homogeneous @ frame.homogeneous @ np.linalg.inv(motion)
            chain.append(ChainJoint(
                model.names[j], parent_group, fixed, prismatic,
                float(model.lowerPositionLimit[self.active_q_indices[k]]),
                float(model.upperPositionLimit[self.active_q_indices[k]]),
            ))  # fmt: skip
        self.chain: tuple[ChainJoint, ...] = tuple(chain)
        self.lower_limits = np.array([c.lower for c in chain])
        self.upper_limits = np.array([c.upper for c in chain])

        # ---- robot solids
        geometry_data = pin.GeometryData(geometry)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data, self.q_held)
        solids = []
        for i, obj in enumerate(geometry.geometryObjects):
            group = group_of_joint[obj.parentJoint]
            in_group = canonical[group].inverse() * geometry_data.oMg[i]
            solids.append(self._solid(obj.name, model.frames[obj.parentFrame].name, group, in_group, obj.geometry, i))
        self.robot_count = len(solids)

        # ---- obstacles, in the base frame, as objects of the root
        to_base = np.linalg.inv(self.base_pose)
        self.obstacle_ids: list[str] = []
        for obstacle in scene.obstacles:
            if not obstacle.check_collision:
                continue
            for k, part in enumerate(obstacle.parts):
                _check_shape(obstacle.id, part.shape)
                pose = _check_pose(f"the pose of obstacle '{obstacle.id}' part {k}", part.pose)
                placement = _se3(to_base @ pose)
                shape = coal_shape(part.shape)
                name = f"{obstacle.id}/{k}"
                index = geometry.addGeometryObject(pin.GeometryObject(name, 0, 0, placement, shape))
                solids.append(self._solid(name, obstacle.id, 0, placement, shape, index))
            self.obstacle_ids.append(obstacle.id)
        self.solids: tuple[Solid, ...] = tuple(solids)

        self._frame_matrices = [self._frame_matrix(joint.fixed) for joint in chain]
        self.lever_arms = self._lever_arms()

    # ------------------------------------------------------------ construction helpers

    def _check_rigid(self, data: pin.Data, active_ids: list[int], held: list[pin.SE3]) -> None:
        """Every joint must stay fixed relative to its group when the active joints move
        (this rejects, e.g., a mimic joint that follows an active joint)."""
        model = self.model
        rng = np.random.default_rng(0)
        for _ in range(3):
            q = self.q_held.copy()
            q[self.active_q_indices] = rng.uniform(-1.0, 1.0, self.dof)
            pin.forwardKinematics(model, data, q)
            for j in range(1, model.njoints):
                g = self.group_of_joint[j]
                anchor = active_ids[g - 1] if g else 0
                if j == anchor:
                    continue
                before = held[anchor].inverse() * held[j]
                after = data.oMi[anchor].inverse() * data.oMi[j]
                if not before.isApprox(after, 1e-9):
                    raise InvalidRequestError(
                        f"joint '{model.names[j]}' moves with the active joints but is not one of them",
                        hint="a mimic joint may only follow a passive joint; make its leader passive or active",
                        code=ErrorCode.INVALID_JOINT_NAMES,
                    )
        pin.forwardKinematics(model, data, self.q_held)

    def _joint_axis(self, data: pin.Data, j: int) -> tuple[np.ndarray, bool]:
        """The joint's axis in its own frame, and whether it is prismatic (from its motion)."""
        model = self.model
        step = 0.5
        q = self.q_held.copy()
        q[model.joints[j].idx_q] += step
        before = data.oMi[j].copy()
        pin.forwardKinematics(model, data, q)
        relative = before.inverse() * data.oMi[j]
        pin.forwardKinematics(model, data, self.q_held)
        omega = pin.log3(relative.rotation) / step
        if abs(np.linalg.norm(omega) - 1.0) < 1e-9 and np.linalg.norm(relative.translation) < 1e-9:
            return omega, False
        shift = relative.translation / step
        if np.linalg.norm(omega) < 1e-12 and abs(np.linalg.norm(shift) - 1.0) < 1e-9:
            return shift, True
        raise InvalidRequestError(
            f"joint '{model.names[j]}' is neither a rotation about its origin nor a translation",
            hint="active joints must be revolute or prismatic",
            code=ErrorCode.INVALID_JOINT_NAMES,
        )

    @staticmethod
    def _solid(name: str, owner: str, group: int, placement: pin.SE3, geometry: object, index: int) -> Solid:
        offset, half, disc, rounding, solid = _shape_solid(geometry)
        rot = np.array(placement.rotation)
        return Solid(name, owner, group, placement.translation + rot @ offset, rot, half, disc, rounding, solid, index)

    @staticmethod
    def _frame_matrix(fixed: np.ndarray) -> np.ndarray:
        """The 12x13 matrix taking a frame's rows [R (9), t (3), 1] to those of frame @ fixed."""
        rot, shift = fixed[:3, :3], fixed[:3, 3]
        matrix = np.zeros((12, FRAME_ROWS))
        for i in range(3):
            for j in range(3):
                for k in range(3):
                    matrix[3 * i + j, 3 * i + k] = rot[k, j]
            for k in range(3):
                matrix[9 + i, 3 * i + k] = shift[k]
            matrix[9 + i, 9 + i] = 1.0
        return matrix

    # ------------------------------------------------------------ batched kinematics

    def frames(self, q_active: np.ndarray) -> np.ndarray:
        """Every group's frame for many configurations, shape (groups, 13, N).

        Rows: the rotation (row-major, 9), the translation (3), a row of ones; the
        frames are canonical group frames in the robot's base frame. ``q_active``
        has shape (N, dof), rad (m).

        The joint angles' sines and cosines are taken in float32 (numpy's float64
        cos is ten times slower) after reducing the angles to [-pi, pi], and
        corrected to first order for the rounding of the angle: an error of about
        1e-7 per factor, under 1e-6 m on the KR5's points, which the broad phase's
        margins (`broadphase.APART_MARGIN_M`, 2e-5 m) cover.
        """
        q = np.asarray(q_active, dtype=float).T  # (dof, N)
        count = q.shape[1]
        out = np.empty((self.groups, FRAME_ROWS, count))
        root = out[0]
        root[:] = 0.0
        root[[0, 4, 8, 12]] = 1.0
        wrapped = q - _TWO_PI * np.round(q * (1.0 / _TWO_PI))
        single = wrapped.astype(np.float32)
        rest = wrapped - single  # what float32 rounding dropped, < 1.2e-7 rad
        c32, s32 = np.cos(single).astype(float), np.sin(single).astype(float)
        cosines = c32 - s32 * rest  # first order in the dropped part: error ~1e-14
        sines = s32 + c32 * rest
        for k, joint in enumerate(self.chain):
            moved = np.dot(self._frame_matrices[k], out[joint.parent_group])  # (12, N): parent @ fixed
            frame = out[k + 1]
            if joint.prismatic:
                frame[:12] = moved
                frame[9:12] += q[k] * moved[2:9:3]
            else:
                c, s = cosines[k], sines[k]
                col0, col1 = moved[0:9:3], moved[1:9:3]
                np.multiply(col0, c, out=frame[0:9:3])
                frame[0:9:3] += col1 * s
                np.multiply(col1, c, out=frame[1:9:3])
                frame[1:9:3] -= col0 * s
                frame[2:9:3] = moved[2:9:3]
                frame[9:12] = moved[9:12]
            frame[12] = 1.0
        return out

    def feature_rows(self, solid: Solid, frame: np.ndarray | None = None) -> np.ndarray:
        """The 12x13 matrix giving, from the rows of the solid's group frame, its centre (3)
        and axes a1, a2, a3 (3 each) in the base frame, or in ``frame`` (4x4, base frame) if given."""
        rows = np.zeros((12, FRAME_ROWS))
        c0, a0 = solid.centre, solid.axes
        for i in range(3):
            rows[i, 3 * i : 3 * i + 3] = c0
            rows[i, 9 + i] = 1.0
            for m in range(3):
                rows[3 + 3 * m + i, 3 * i : 3 * i + 3] = a0[:, m]
        if frame is not None:
            inv = np.linalg.inv(frame)
            rot, shift = inv[:3, :3], inv[:3, 3]
            out = np.zeros_like(rows)
            for block in range(4):
                out[3 * block : 3 * block + 3] = rot @ rows[3 * block : 3 * block + 3]
            out[0:3, 12] += shift
            rows = out
        return rows

    # ------------------------------------------------------------ motion bounds

    def ancestors(self, group: int) -> list[int]:
        """The active joints (chain indices) that move ``group``, root first."""
        path: list[int] = []
        while group > 0:
            path.append(group - 1)
            group = self.chain[group - 1].parent_group
        return path[::-1]

    def pair_lever_arms(self, i: int, j: int) -> np.ndarray:
        """Per active joint, a bound on how fast solid j moves relative to solid i, shape (dof,), m/rad.

        A joint above both moves them together and counts 0; a joint that moves only
        one of them counts that solid's lever arm (`lever_arms`). So for any straight
        joint-space step dq, no point of one solid moves relative to the other by more
        than ``pair_lever_arms(i, j) @ abs(dq)``.
        """
        above_i = set(self.ancestors(self.solids[i].group))
        above_j = set(self.ancestors(self.solids[j].group))
        arms = np.zeros(self.dof)
        for k in above_j - above_i:
            arms[k] += self.lever_arms[j, k]
        for k in above_i - above_j:
            arms[k] += self.lever_arms[i, k]
        return arms

    def _lever_arms(self) -> np.ndarray:
        """Per solid and active joint, a bound on the distance of the solid's points from
        the joint's axis over every configuration, shape (solids, dof), m; 0 where the
        joint does not move the solid.

        For the joint's own group it is the largest distance of the shape's hull points
        from the axis (exact up to the disc's circumscribed polygon). Further down the
        chain the arm is bounded by the triangle inequality: the radial distance of the
        next joint's origin from the axis, plus the lengths of the fixed offsets between
        the following joints, plus the solid's centre offset and bounding radius.
        Prismatic joints on the way add their largest extension; a prismatic joint's own
        entry is 1 (a shift moves every point beyond it by exactly the shift).
        """
        arms = np.zeros((len(self.solids), self.dof))
        ancestors: list[list[int]] = [[] for _ in range(self.groups)]  # joints (chain indices) above each group
        for k, joint in enumerate(self.chain):
            ancestors[k + 1] = ancestors[joint.parent_group] + [k]
        for s, solid in enumerate(self.solids):
            path = ancestors[solid.group]  # the joints from the root down to the solid's group
            for pos, k in enumerate(path):
                if pos == len(path) - 1:  # the joint of the solid's own group
                    pts = solid.points()
                    arm = float(np.max(np.hypot(pts[:, 0], pts[:, 1]))) + solid.round_radius
                else:
                    nxt = self.chain[path[pos + 1]]
                    arm = float(np.hypot(nxt.fixed[0, 3], nxt.fixed[1, 3]))
                    for later in path[pos + 2 :]:
                        arm += float(np.linalg.norm(self.chain[later].fixed[:3, 3]))
                    for later in path[pos + 1 :]:
                        if self.chain[later].prismatic:
                            arm += max(abs(self.chain[later].lower), abs(self.chain[later].upper))
                    arm += float(np.linalg.norm(solid.centre)) + solid.bounding_radius
                # a shift moves every point beyond it by exactly |dq|
                arms[s, k] = 1.0 if self.chain[k].prismatic else arm
        return arms
