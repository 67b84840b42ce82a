"""What a client sends to Sarathi and gets back: key points, obstacles, results (no ROS here).

Units are SI throughout: joint values in rad (m for a prismatic joint), positions in m,
orientations as unit quaternions ``(x, y, z, w)``, times in s. Arrays are numpy arrays,
read-only; "shape (n, dof)" means one row per point, one column per joint of
``joint_names``. Every check here runs before anything is sent and raises
`InvalidRequestError` (or a subclass) with a hint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError, InvalidSceneError, error_for
from sarathi_core.framework.trajectory import Trajectory  # noqa: F401 - a result type of the client

# ------------------------------------------------------------------ checks


def frozen(values: Any, dtype: type = float) -> np.ndarray:
    """`values` as a read-only array (what every result holds)."""
    array = np.array(values, dtype=dtype)
    array.setflags(write=False)
    return array


def finite_vector(
    values: Any, what: str, length: int | None = None, code: ErrorCode = ErrorCode.INVALID_JOINT_VALUES
) -> np.ndarray:
    """`values` as a read-only float vector; refuses a non-number, NaN, infinity or a wrong length
    (with the exception of `code`)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
        raise error_for(
            code,
            f"{what} must be a sequence of numbers, not {type(values).__name__}",
            hint="e.g. [0.0, -1.57, 1.57, 0.0, 1.2, 0.0]",
        )
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise error_for(code, f"{what} must be numbers: {list(values)!r}", hint="give plain numbers") from exc
    if array.ndim != 1 or array.size == 0:
        raise error_for(
            code,
            f"{what} must be a non-empty flat list of numbers, got shape {array.shape}",
            hint="one value per joint (or coordinate)",
        )
    if length is not None and array.size != length:
        raise error_for(
            code, f"{what} has {array.size} values; it takes {length}", hint=f"give exactly {length} numbers"
        )
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise error_for(
            code,
            f"{what}: value {bad[0] + 1} is {array[bad[0]]}; every value must be a finite number",
            hint="check for NaN or infinity in what you computed",
        )
    array.setflags(write=False)
    return array


def check_scaling(value: float, name: str) -> float:
    """`value` if it is a fraction in [0, 1] (0 = the component's default)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0.0 <= value <= 1.0:
        raise InvalidRequestError(
            f"{name} {value!r} is outside [0, 1]",
            hint="a fraction of the joint limits, e.g. 0.5; 0 = the component's default",
        )
    return float(value)


def check_non_negative(value: float, name: str, unit: str = "s") -> float:
    """`value` if it is a finite number >= 0 (a time in s, a tolerance; 0 = the component's default)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not (math.isfinite(value) and value >= 0):
        raise InvalidRequestError(
            f"{name} {value!r} is not a number >= 0", hint=f"in {unit}, e.g. 2.0; 0 = the component's default"
        )
    return float(value)


def _names(names: Sequence[str], what: str, count: int | None = None) -> tuple[str, ...]:
    if isinstance(names, str) or not all(isinstance(n, str) and n for n in names):
        raise InvalidRequestError(
            f"{what}: joint names must be a list of non-empty strings, not {names!r}",
            hint="e.g. names=('a1', 'a2')",
            code=ErrorCode.INVALID_JOINT_NAMES,
        )
    names = tuple(names)
    if len(set(names)) != len(names):
        raise InvalidRequestError(
            f"{what}: a joint is named twice in {names}",
            hint="name every joint once",
            code=ErrorCode.INVALID_JOINT_NAMES,
        )
    if names and count is not None and len(names) != count:
        raise InvalidRequestError(
            f"{what}: {len(names)} joint names but {count} values",
            hint="one value per name, or no names (then: the active joints in order)",
            code=ErrorCode.INVALID_JOINT_VALUES,
        )
    return names


def unit_quaternion(quat_xyzw: Any, what: str = "quat_xyzw") -> np.ndarray:
    """`quat_xyzw` normalised; refuses one whose norm is off 1 by more than 1 % (a likely mistake)."""
    quat = np.array(finite_vector(quat_xyzw, what, 4, ErrorCode.INVALID_REQUEST))
    norm = float(np.linalg.norm(quat))
    if abs(norm - 1.0) > 0.01:
        raise InvalidRequestError(
            f"{what} {tuple(quat.tolist())} is not a unit quaternion (norm {norm:.3g})",
            hint="give (x, y, z, w) with x²+y²+z²+w² = 1; (0, 0, 0, 1) is no rotation",
        )
    return frozen(quat / norm)


# -------------------------------------------------------------- key points


@dataclass(frozen=True, eq=False)
class JointKeyPoint:
    """A position in joint space.

    Attributes:
        positions: shape (k,), rad (m for a prismatic joint).
        names: the joints of `positions`; empty = the robot's active joints in order.
        tolerance: rad; 0 = the component's default.
    """

    positions: np.ndarray
    names: tuple[str, ...] = ()
    tolerance: float = 0.0


@dataclass(frozen=True, eq=False)
class PoseKeyPoint:
    """A pose of a named link (reached through inverse kinematics).

    Attributes:
        xyz: shape (3,), m, of `link` in `frame`.
        quat_xyzw: shape (4,), unit quaternion (x, y, z, w).
        link: empty = the robot's tip link (the tcp).
        frame: empty = the robot's base frame.
        position_tolerance: m; orientation_tolerance: rad; 0 = the component's default.
    """

    xyz: np.ndarray
    quat_xyzw: np.ndarray
    link: str = ""
    frame: str = ""
    position_tolerance: float = 0.0
    orientation_tolerance: float = 0.0


KeyPoint = JointKeyPoint | PoseKeyPoint


def joint(positions: Sequence[float], names: Sequence[str] = (), tolerance: float = 0.0) -> JointKeyPoint:
    """A joint key point: `positions` in rad (m for prismatic joints), of `names` or of the active joints."""
    values = finite_vector(positions, "joint key point")
    return JointKeyPoint(
        values, _names(names, "joint key point", values.size), check_non_negative(tolerance, "tolerance", "rad")
    )


def pose(
    xyz: Sequence[float],
    quat_xyzw: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    link: str = "",
    frame: str = "",
    position_tolerance: float = 0.0,
    orientation_tolerance: float = 0.0,
) -> PoseKeyPoint:
    """A Cartesian key point: `link` (default the tcp) at `xyz` (m) turned by `quat_xyzw` in `frame`
    (default the robot's base frame)."""
    for name, text in (("link", link), ("frame", frame)):
        if not isinstance(text, str):
            raise InvalidRequestError(
                f"pose key point: {name} must be a string, not {text!r}", hint="e.g. link='tcp'; empty = the default"
            )
    check_non_negative(position_tolerance, "position_tolerance", "m")
    check_non_negative(orientation_tolerance, "orientation_tolerance", "rad")
    return PoseKeyPoint(
        finite_vector(xyz, "pose key point xyz", 3, ErrorCode.INVALID_REQUEST),
        unit_quaternion(quat_xyzw, "pose key point quat_xyzw"),
        link,
        frame,
        float(position_tolerance),
        float(orientation_tolerance),
    )


def key_points(points: Sequence[Any], what: str = "move_to") -> tuple[KeyPoint, ...]:
    """The key points of a request: each a `joint(...)`/`pose(...)`, or a plain list of joint values.

    Refuses an empty request and joint key points without names of differing lengths.
    """
    if not points:
        raise InvalidRequestError(
            f"{what} needs at least one key point",
            hint="the last key point is the destination, e.g. joint([0, -1.57, 1.57, 0, 1.2, 0])",
        )
    out: list[KeyPoint] = []
    for index, point in enumerate(points, 1):
        if isinstance(point, (JointKeyPoint, PoseKeyPoint)):
            out.append(point)
        elif isinstance(point, (Sequence, np.ndarray)) and not isinstance(point, (str, bytes)):
            out.append(joint(point))
        else:
            raise InvalidRequestError(
                f"{what}: key point {index} is a {type(point).__name__}",
                hint="give joint(positions) or pose(xyz, quat_xyzw), or a list of joint values",
            )
    lengths = {p.positions.size for p in out if isinstance(p, JointKeyPoint) and not p.names}
    if len(lengths) > 1:
        raise InvalidRequestError(
            f"{what}: joint key points of different lengths {sorted(lengths)}",
            hint="give every key point one value per active joint (or name the joints)",
            code=ErrorCode.INVALID_JOINT_VALUES,
        )
    return tuple(out)


def start_state(start: Any) -> JointKeyPoint | None:
    """A request's start: None (the robot's current state), joint values, or a `joint(...)`."""
    if start is None or isinstance(start, JointKeyPoint):
        return start
    if isinstance(start, PoseKeyPoint):
        raise InvalidRequestError("start must be joint values, not a pose", hint="give joint(...) or None")
    return joint(start)


def waypoints(path: Any, joint_names: Sequence[str] = ()) -> np.ndarray:
    """A path of joint values as a read-only array, shape (n, dof), rad, n >= 1; `joint_names` (if
    given) name its columns."""
    try:
        array = np.array(path, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidRequestError(
            f"a path must be rows of numbers (n, dof), not {type(path).__name__}",
            hint="e.g. [[0, -1.57, 1.57, 0, 1.2, 0], [0.5, -1.2, 1.4, 0, 1.0, 0]]",
            code=ErrorCode.INVALID_JOINT_VALUES,
        ) from exc
    if array.ndim != 2 or array.shape[0] == 0 or array.shape[1] == 0:
        raise InvalidRequestError(
            f"a path must have shape (n, dof), one row per waypoint; got {array.shape}",
            hint="one row per waypoint, one value per joint",
            code=ErrorCode.INVALID_JOINT_VALUES,
        )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        raise InvalidRequestError(
            f"path point {bad[0][0] + 1}, value {bad[0][1] + 1} is {array[tuple(bad[0])]}; "
            "every value must be a finite number",
            hint="check the path",
            code=ErrorCode.INVALID_JOINT_VALUES,
        )
    _names(joint_names, "path", array.shape[1])
    array.setflags(write=False)
    return array


# ---------------------------------------------------------------- obstacles

SHAPE_DIMENSIONS = {"box": ("x", "y", "z"), "sphere": ("radius",), "cylinder": ("radius", "height")}


@dataclass(frozen=True, eq=False)
class Part:
    """One shape of an obstacle.

    Attributes:
        kind: "box", "sphere", "cylinder" or "mesh".
        dimensions: m; box: full side lengths (x, y, z); sphere: (radius,); cylinder:
            (radius, height), axis along the part's z; mesh: ().
        xyz: shape (3,), m; quat_xyzw: shape (4,): the part's pose in the obstacle's frame.
        vertices: mesh only, shape (v, 3), m; triangles: shape (t, 3), vertex indices.
    """

    kind: str
    dimensions: tuple[float, ...]
    xyz: np.ndarray
    quat_xyzw: np.ndarray
    vertices: np.ndarray = field(default_factory=lambda: frozen(np.zeros((0, 3))))
    triangles: np.ndarray = field(default_factory=lambda: frozen(np.zeros((0, 3)), np.int64))


@dataclass(frozen=True, eq=False)
class Obstacle:
    """An obstacle of the planning scene.

    Attributes:
        id: unique in the scene.
        parts: its shapes, each posed in `frame`.
        frame: empty = the robot's base frame; "world" = the scene's world frame.
        visual_only: shown, never checked for collisions.
    """

    id: str
    parts: tuple[Part, ...]
    frame: str = ""
    visual_only: bool = False


def _primitive(
    kind: str, name: str, dimensions: Sequence[float], xyz: Sequence[float], quat_xyzw: Sequence[float], frame: str
) -> Obstacle:
    if not isinstance(name, str) or not name:
        raise InvalidSceneError(f"an obstacle needs a name (id), not {name!r}", hint="e.g. box('crate', ...)")
    labels = SHAPE_DIMENSIONS[kind]
    sizes = finite_vector(
        dimensions, f"{kind} '{name}' dimensions ({', '.join(labels)})", len(labels), ErrorCode.INVALID_SCENE
    )
    if np.any(sizes <= 0):
        raise InvalidSceneError(
            f"{kind} '{name}': dimensions must be > 0 m, got {sizes.tolist()}",
            hint=f"give {', '.join(labels)} in metres",
        )
    part = Part(
        kind,
        tuple(sizes.tolist()),
        finite_vector(xyz, f"{kind} '{name}' xyz", 3, ErrorCode.INVALID_SCENE),
        unit_quaternion(quat_xyzw, f"{kind} '{name}' quat_xyzw"),
    )
    return Obstacle(name, (part,), frame)


def box(
    name: str, size: Sequence[float], xyz: Sequence[float], quat_xyzw: Sequence[float] = (0, 0, 0, 1), frame: str = ""
) -> Obstacle:
    """A box obstacle: full side lengths `size` (m), centred at `xyz` (m) in `frame` (default: robot base)."""
    return _primitive("box", name, size, xyz, quat_xyzw, frame)


def sphere(name: str, radius: float, xyz: Sequence[float], frame: str = "") -> Obstacle:
    """A sphere obstacle of `radius` (m) centred at `xyz` (m)."""
    return _primitive("sphere", name, [radius], xyz, (0, 0, 0, 1), frame)


def cylinder(
    name: str,
    radius: float,
    height: float,
    xyz: Sequence[float],
    quat_xyzw: Sequence[float] = (0, 0, 0, 1),
    frame: str = "",
) -> Obstacle:
    """A cylinder obstacle (axis along its z), centred at `xyz` (m)."""
    return _primitive("cylinder", name, [radius, height], xyz, quat_xyzw, frame)


def obstacles(objects: Any) -> tuple[Obstacle, ...]:
    """One obstacle or a sequence of them; refuses anything else and repeated ids."""
    items = (objects,) if isinstance(objects, Obstacle) else tuple(objects)
    for item in items:
        if not isinstance(item, Obstacle):
            raise InvalidSceneError(
                f"not an obstacle: {item!r}",
                hint="give a scene file path, or box(...), sphere(...), cylinder(...) objects",
            )
    ids = [o.id for o in items]
    if len(set(ids)) != len(ids):
        raise InvalidSceneError(f"two obstacles share an id in {ids}", hint="give every obstacle its own id")
    return items


# ----------------------------------------------------------------- results


@dataclass(frozen=True, eq=False)
class ErrorInfo:
    """An error code with its message and hint, as a component reports it."""

    code: ErrorCode
    message: str = ""
    hint: str = ""


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A collision-free path (``plan``).

    Attributes:
        joint_names: the columns of `path` (the active joints).
        path: shape (n, dof), rad: the start, the waypoints and the destination.
        key_point_indices: the row of `path` of each key point, in order.
        planner: the plugin that planned it; planning_time: s; length: rad (joint-space).
    """

    joint_names: tuple[str, ...]
    path: np.ndarray
    key_point_indices: tuple[int, ...]
    planner: str
    planning_time: float
    length: float


@dataclass(frozen=True, eq=False)
class MoveResult:
    """A motion planned, timed and (unless plan_only) executed (``move_to``).

    Attributes:
        joint_names: the columns of `path` and of the trajectory (the active joints).
        path: shape (n, dof), rad, the planned waypoints from the start.
        trajectory: the timed path.
        planner, trajectory_generator, controller: the plugins used ("" for one not used).
        planning_time, timing_time: s spent planning and timing; duration: s, the
            trajectory's; execution_time: s the robot moved (0 with plan_only).
        final_joint_names, final_positions: shape (j,), rad, the robot's joints at the end
            (empty with plan_only); final_error: rad, the largest active joint's distance from
            the destination (0 with plan_only).
    """

    joint_names: tuple[str, ...]
    path: np.ndarray
    trajectory: Trajectory
    planner: str
    trajectory_generator: str
    controller: str
    planning_time: float
    timing_time: float
    duration: float
    execution_time: float
    final_joint_names: tuple[str, ...]
    final_positions: np.ndarray
    final_error: float
    plan_only: bool


@dataclass(frozen=True, eq=False)
class ExecuteResult:
    """A path or trajectory executed (``execute``).

    Attributes:
        controller: the plugin that moved the robot.
        final_joint_names, final_positions: shape (j,), rad, the robot's joints at the end.
        final_error: rad, largest active joint's distance from the path's end;
        max_tracking_error: rad, the largest distance from the path on the way;
        execution_time: s.
    """

    controller: str
    final_joint_names: tuple[str, ...]
    final_positions: np.ndarray
    final_error: float
    max_tracking_error: float
    execution_time: float


@dataclass(frozen=True, eq=False)
class FreeMotionResult:
    """A free motion done: the robot's joints at the end (shape (j,), rad) and the largest
    active joint's distance from the target, rad."""

    final_joint_names: tuple[str, ...]
    final_positions: np.ndarray
    final_error: float


@dataclass(frozen=True, eq=False)
class LinkPose:
    """The pose of `link` in `frame`: xyz, shape (3,), m; quat_xyzw, shape (4,)."""

    link: str
    frame: str
    xyz: np.ndarray
    quat_xyzw: np.ndarray


@dataclass(frozen=True, eq=False)
class Position:
    """The robot's position: every joint (active first, then passive; rad) and a link's pose."""

    joint_names: tuple[str, ...]
    positions: np.ndarray
    pose: LinkPose


@dataclass(frozen=True, eq=False)
class IKResult:
    """IK solutions of a pose, best (closest to the seed) first.

    Attributes:
        joint_names: the columns of `solutions` (every joint of the robot).
        solutions: shape (k, j), rad; `positions` is the first.
        position_error: m; orientation_error: rad, of the first solution.
    """

    joint_names: tuple[str, ...]
    solutions: np.ndarray
    position_error: float
    orientation_error: float

    @property
    def positions(self) -> np.ndarray:
        return self.solutions[0]


@dataclass(frozen=True, eq=False)
class Scene:
    """The planning scene: its obstacles (posed in `base_frame`), revision, and the robot's
    joints as the planner holds them (rad)."""

    robot_name: str
    base_frame: str
    revision: int
    obstacles: tuple[Obstacle, ...]
    joint_names: tuple[str, ...]
    positions: np.ndarray

    def ids(self) -> list[str]:
        return [o.id for o in self.obstacles]


@dataclass(frozen=True, eq=False)
class SceneChange:
    """What ``set_scene`` left: every obstacle id now in the scene, and the scene's revision."""

    object_ids: tuple[str, ...]
    revision: int


@dataclass(frozen=True, eq=False)
class ComponentInfo:
    """One component's status (see ``./sarathi status``).

    Attributes:
        name: e.g. "path_planner"; node: "/sarathi/path_planner"; lifecycle_state: "active", ...
        plugin, plugin_loaded, available_plugins: its plugin ("" for a component without).
        activity: "idle", "busy", "error" or "inactive"; detail: what it is doing.
        last_error: its last error (code SUCCESS when none); values: component-specific figures.
    """

    name: str
    node: str
    lifecycle_state: str
    plugin: str
    plugin_loaded: bool
    available_plugins: tuple[str, ...]
    activity: str
    detail: str
    last_error: ErrorInfo
    values: dict[str, str]


@dataclass(frozen=True, eq=False)
class SystemStatus:
    """Every component's status as the event processor last heard it, and the latched fault."""

    components: tuple[ComponentInfo, ...]
    fault_active: bool
    fault: ErrorInfo

    def component(self, name: str) -> ComponentInfo:
        for info in self.components:
            if name in (info.name, info.node):
                return info
        raise KeyError(f"no status of '{name}'; known: {', '.join(c.name for c in self.components)}")


@dataclass(frozen=True, eq=False)
class Feedback:
    """Progress of a running goal.

    Attributes:
        stage: "queued", "planning", "timing", "executing" (move_to), "planning" (plan),
            "executing" (execute), "moving" (free_motion).
        progress: 0..1 within the stage.
        tracking_error: rad, while executing (0 otherwise).
        joint_names, positions: the robot's joints (rad) while it moves (empty otherwise).
        detail: e.g. the planner's status.
    """

    stage: str
    progress: float
    tracking_error: float = 0.0
    joint_names: tuple[str, ...] = ()
    positions: np.ndarray = field(default_factory=lambda: frozen(()))
    detail: str = ""
