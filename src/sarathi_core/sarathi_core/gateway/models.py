"""The gateway's request and response bodies (pydantic), and their conversion to and from the client
library's types (`sarathi_core.client.types`, which checks every value the same way for Python and
HTTP clients). Units are SI and named in the fields: ``_rad``, ``_m``, ``_s``; orientations are unit
quaternions (x, y, z, w). No rclpy here.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sarathi_core.client import types as t
from sarathi_core.framework.errors import ErrorCode


class Body(BaseModel):
    """Every request body: unknown fields, NaN and infinity are refused; types are not coerced
    (``"0.5"`` is not a number)."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class Answer(BaseModel):
    """Every response body."""

    model_config = ConfigDict(allow_inf_nan=True)


Scaling = Annotated[float, Field(ge=0.0, le=1.0)]
Plugin = Annotated[str, Field(max_length=200, description="Plugin for this request; empty = the component's own.")]
#: a coordinate, m, or a joint value, rad: far beyond any robot, within what every solver can compute with
Number = Annotated[float, Field(ge=-1e3, le=1e3)]
Vector = Annotated[list[Number], Field(max_length=64)]
Xyz = Annotated[list[Number], Field(min_length=3, max_length=3)]
Quat = Annotated[list[Annotated[float, Field(ge=-1.0, le=1.0)]], Field(min_length=4, max_length=4)]


# ---------------------------------------------------------------- requests
class JointKeyPoint(Body):
    """A position in joint space."""

    type: Literal["joint"] = Field(description="Key point kind.")
    positions_rad: Vector = Field(min_length=1, description="Joint values, rad (m for a prismatic joint).")
    joint_names: list[str] = Field(
        default=[], max_length=64, description="Joints of positions_rad; empty = the robot's active joints in order."
    )
    tolerance_rad: float = Field(default=0.0, ge=0.0, description="Tolerance, rad; 0 = the component's default.")

    def to_client(self) -> t.JointKeyPoint:
        return t.joint(self.positions_rad, self.joint_names, self.tolerance_rad)


class PoseKeyPoint(Body):
    """A pose of a named link, reached through inverse kinematics."""

    type: Literal["pose"] = Field(description="Key point kind.")
    xyz_m: Xyz = Field(description="Position of the link, m, in `frame`.")
    quat_xyzw: Quat = Field(default=[0.0, 0.0, 0.0, 1.0], description="Orientation, unit quaternion (x, y, z, w).")
    link: str = Field(default="", max_length=200, description="Link to place; empty = the tcp.")
    frame: str = Field(default="", max_length=200, description="Frame of the pose; empty = the robot's base frame.")
    position_tolerance_m: float = Field(default=0.0, ge=0.0, description="m; 0 = the component's default.")
    orientation_tolerance_rad: float = Field(default=0.0, ge=0.0, description="rad; 0 = the component's default.")

    def to_client(self) -> t.PoseKeyPoint:
        return t.pose(
            self.xyz_m, self.quat_xyzw, self.link, self.frame, self.position_tolerance_m, self.orientation_tolerance_rad
        )


KeyPoint = Annotated[JointKeyPoint | PoseKeyPoint, Field(discriminator="type")]
KeyPoints = Annotated[
    list[KeyPoint], Field(min_length=1, max_length=100, description="Key points in order; the last is the destination.")
]


class MoveToRequest(Body):
    """Plan a collision-free path through the key points, time it and move the robot along it."""

    key_points: KeyPoints
    planner: Plugin = ""
    generator: Plugin = ""
    controller: Plugin = ""
    velocity_scaling: Scaling = Field(default=0.0, description="Fraction of the joint velocity limits; 0 = default.")
    acceleration_scaling: Scaling = Field(
        default=0.0, description="Fraction of the acceleration limits; 0 = as velocity_scaling."
    )
    planning_time_s: float = Field(default=0.0, ge=0.0, le=3600.0, description="s; 0 = the planner's default.")
    plan_only: bool = Field(default=False, description="Plan and time, do not move (execute it later by its job id).")
    start_rad: Vector | None = Field(
        default=None, description="Joint values to plan from, rad; null = the robot's current state."
    )


class PlanRequest(Body):
    """A collision-free path through the key points; nothing moves."""

    key_points: KeyPoints
    planner: Plugin = ""
    planning_time_s: float = Field(default=0.0, ge=0.0, le=3600.0, description="s; 0 = the planner's default.")
    start_rad: Vector | None = Field(
        default=None, description="Joint values to plan from, rad; null = the robot's current state."
    )


class ExecuteRequest(Body):
    """Move the robot along a path: the result of a finished plan or move_to job (`job`), or waypoints."""

    job: str = Field(
        default="",
        max_length=64,
        description="Id of a succeeded plan or move_to (plan_only) job whose "
        "path (and trajectory) is executed; or give path_rad.",
    )
    path_rad: list[Vector] = Field(
        default=[], max_length=100000, description="Waypoints, shape (n, dof), rad, of joint_names."
    )
    joint_names: list[str] = Field(
        default=[], max_length=64, description="Columns of path_rad; empty = the active joints in order."
    )
    controller: Plugin = ""
    velocity_scaling: Scaling = Field(default=0.0, description="Fraction of the joint velocity limits; 0 = default.")


class FreeMotionRequest(Body):
    """Move straight in joint space, bypassing planning (the line is checked for collisions unless told not to)."""

    positions_rad: Vector = Field(min_length=1, description="Target joint values, rad.")
    joint_names: list[str] = Field(
        default=[], max_length=64, description="Joints of positions_rad; empty = the active joints in order."
    )
    velocity_scaling: Scaling = Field(default=0.0, description="Fraction of the joint velocity limits; 0 = default.")
    skip_collision_check: bool = Field(default=False, description="Do not check the straight line for collisions.")


class ResetRequest(Body):
    robot: bool = Field(default=False, description="Also reset the robot's link.")


class Obstacle(Body):
    """A primitive obstacle of the planning scene."""

    id: str = Field(min_length=1, max_length=200, description="Unique in the scene.")
    kind: Literal["box", "sphere", "cylinder"] = Field(description="Shape.")
    dimensions_m: list[Number] = Field(
        min_length=1,
        max_length=3,
        description="m; box: full side lengths (x, y, z); "
        "sphere: (radius); cylinder: (radius, height), axis along its z.",
    )
    xyz_m: Xyz = Field(description="Centre, m, in `frame`.")
    quat_xyzw: Quat = Field(default=[0.0, 0.0, 0.0, 1.0], description="Orientation, unit quaternion (x, y, z, w).")
    frame: str = Field(default="", max_length=200, description="Empty = the robot's base frame; 'world' = the scene's.")

    def to_client(self) -> t.Obstacle:
        if self.kind == "box":
            return t.box(self.id, self.dimensions_m, self.xyz_m, self.quat_xyzw, self.frame)
        if self.kind == "sphere":
            if len(self.dimensions_m) != 1:
                t.finite_vector(
                    self.dimensions_m, f"sphere '{self.id}' dimensions (radius)", 1, ErrorCode.INVALID_SCENE
                )
            return t.sphere(self.id, self.dimensions_m[0], self.xyz_m, self.frame)
        if len(self.dimensions_m) != 2:
            t.finite_vector(
                self.dimensions_m, f"cylinder '{self.id}' dimensions (radius, height)", 2, ErrorCode.INVALID_SCENE
            )
        return t.cylinder(self.id, self.dimensions_m[0], self.dimensions_m[1], self.xyz_m, self.quat_xyzw, self.frame)


class SceneRequest(Body):
    """Load a scene file (a path on the gateway's machine) or put obstacles into the planning scene."""

    file_path: str = Field(
        default="",
        max_length=4096,
        description="YAML or Open Inventor scene file on the gateway's machine; or give objects.",
    )
    objects: list[Obstacle] = Field(default=[], max_length=1000, description="Obstacles.")
    mode: Literal["replace", "add"] = Field(
        default="replace", description="'replace' every obstacle, or 'add' (replacing those of the same id)."
    )


class IKRequest(Body):
    """Joint values that put a link at a pose."""

    xyz_m: Xyz = Field(description="Position, m, in `frame`.")
    quat_xyzw: Quat = Field(default=[0.0, 0.0, 0.0, 1.0], description="Orientation, unit quaternion (x, y, z, w).")
    link: str = Field(default="", max_length=200, description="Empty = the tcp.")
    frame: str = Field(default="", max_length=200, description="Empty = the robot's base frame.")
    seed_rad: Vector | None = Field(
        default=None, description="Joint values to start from, rad; null = the current state."
    )
    max_solutions: int = Field(default=1, ge=1, le=64, description="Solutions wanted, closest to the seed first.")


class FKRequest(Body):
    """The pose of a link for joint values."""

    positions_rad: Vector = Field(min_length=1, description="Joint values, rad (the active joints, or all).")
    joint_names: list[str] = Field(default=[], max_length=64, description="Joints of positions_rad; empty = in order.")
    link: str = Field(default="", max_length=200, description="Empty = the tcp.")


ParameterValue = bool | int | float | str | list[bool] | list[int] | list[float] | list[str]


class ParameterSetRequest(Body):
    value: ParameterValue = Field(description="New value, of the parameter's type (see its listing).")


class LifecycleRequest(Body):
    transition: Literal["configure", "activate", "deactivate", "cleanup", "shutdown"] = Field(
        description="Lifecycle transition to run."
    )


# --------------------------------------------------------------- responses
class ErrorAnswer(Answer):
    """Every error: Sarathi's code (sarathi_msgs/ErrorCode), its name, what went wrong and how to put it right."""

    code: int = Field(description="Error code (sarathi_msgs/ErrorCode), e.g. -41.")
    code_name: str = Field(description="Its name, e.g. NO_IK_SOLUTION.")
    message: str = Field(description="What went wrong.")
    hint: str = Field(description="How to put it right.")
    status: int | None = Field(default=None, description="HTTP status.")
    detail: list[dict[str, Any]] | None = Field(default=None, description="Per-field validation errors.")


class ErrorInfo(Answer):
    code: int = Field(description="Error code; 1 = SUCCESS.")
    code_name: str
    message: str = ""
    hint: str = ""


class LinkPose(Answer):
    link: str = Field(description="Link; empty = the tcp.")
    frame: str = Field(description="Frame of the pose.")
    xyz_m: list[float] = Field(description="Position, m.")
    quat_xyzw: list[float] = Field(description="Orientation, unit quaternion (x, y, z, w).")


class Position(Answer):
    joint_names: list[str] = Field(description="Every joint, active first, then passive.")
    positions_rad: list[float] = Field(description="rad.")
    pose: LinkPose


class IKAnswer(Answer):
    joint_names: list[str] = Field(description="Columns of solutions_rad (every joint).")
    solutions_rad: list[list[float]] = Field(description="Solutions, shape (k, j), rad, best first.")
    position_error_m: float = Field(description="Of the first solution, m.")
    orientation_error_rad: float = Field(description="Of the first solution, rad.")


class Component(Answer):
    name: str
    node: str
    lifecycle_state: str = Field(description="unconfigured, inactive, active or finalized.")
    plugin: str
    plugin_loaded: bool
    available_plugins: list[str]
    activity: str = Field(description="idle, busy, error or inactive.")
    detail: str
    last_error: ErrorInfo
    values: dict[str, str] = Field(description="Component-specific figures.")


class SystemStatus(Answer):
    components: list[Component]
    fault_active: bool
    fault: ErrorInfo


class SceneObstacle(Answer):
    id: str
    frame: str
    visual_only: bool
    parts: list[dict[str, Any]] = Field(
        description="Shapes: kind, dimensions_m, xyz_m, quat_xyzw (meshes: their vertex and triangle counts)."
    )


class Scene(Answer):
    robot_name: str
    base_frame: str
    revision: int
    obstacles: list[SceneObstacle]
    joint_names: list[str]
    positions_rad: list[float]


class SceneChange(Answer):
    object_ids: list[str] = Field(description="Every obstacle now in the scene.")
    revision: int


class Message(Answer):
    message: str


class Parameter(Answer):
    name: str
    type: str = Field(description="bool, integer, double, string, or an array of one.")
    value: Any = None
    description: str
    range: str = Field(description="Allowed range of a number, e.g. '0.001 .. 0.5', or empty.")
    read_only: bool


class ParameterAnswer(Answer):
    component: str
    name: str
    value: Any = None


class LifecycleState(Answer):
    component: str
    state: str = Field(description="unconfigured, inactive, active or finalized.")
    available_transitions: list[str] = []


class Feedback(Answer):
    stage: str = Field(description="queued, planning, timing, executing (move_to); planning; executing; moving.")
    progress: float = Field(description="0..1 within the stage.")
    tracking_error_rad: float
    joint_names: list[str]
    positions_rad: list[float]
    detail: str


class Job(Answer):
    """A long operation (move_to, plan, execute, free_motion): its state, latest feedback and result."""

    id: str
    kind: str = Field(description="move_to, plan, execute or free_motion.")
    state: str = Field(description="running, succeeded, failed or cancelled.")
    created_s: float = Field(description="Unix time it was accepted, s.")
    ended_s: float | None = Field(default=None, description="Unix time it ended, s.")
    feedback: Feedback | None = None
    result: dict[str, Any] | None = Field(
        default=None, description="Its result once succeeded (arrays in SI units, named with their unit)."
    )
    error: ErrorAnswer | None = Field(default=None, description="Why it failed or was cancelled.")
    href: str = Field(description="Its URL: GET for its state, DELETE to cancel it.")


# -------------------------------------------------------------- conversions
def _list(array: Any) -> Any:
    return np.asarray(array).tolist()


def error_info(info: t.ErrorInfo) -> ErrorInfo:
    return ErrorInfo(code=int(info.code), code_name=ErrorCode(info.code).name, message=info.message, hint=info.hint)


def link_pose(value: t.LinkPose) -> LinkPose:
    return LinkPose(link=value.link, frame=value.frame, xyz_m=_list(value.xyz), quat_xyzw=_list(value.quat_xyzw))


def position(value: t.Position) -> Position:
    return Position(
        joint_names=list(value.joint_names), positions_rad=_list(value.positions), pose=link_pose(value.pose)
    )


def ik_answer(value: t.IKResult) -> IKAnswer:
    return IKAnswer(
        joint_names=list(value.joint_names),
        solutions_rad=_list(value.solutions),
        position_error_m=value.position_error,
        orientation_error_rad=value.orientation_error,
    )


def component(value: t.ComponentInfo) -> Component:
    return Component(
        name=value.name,
        node=value.node,
        lifecycle_state=value.lifecycle_state,
        plugin=value.plugin,
        plugin_loaded=value.plugin_loaded,
        available_plugins=list(value.available_plugins),
        activity=value.activity,
        detail=value.detail,
        last_error=error_info(value.last_error),
        values=dict(value.values),
    )


def system_status(value: t.SystemStatus) -> SystemStatus:
    return SystemStatus(
        components=[component(c) for c in value.components],
        fault_active=value.fault_active,
        fault=error_info(value.fault),
    )


def scene(value: t.Scene) -> Scene:
    obstacles = []
    for o in value.obstacles:
        parts = []
        for p in o.parts:
            part: dict[str, Any] = {
                "kind": p.kind,
                "dimensions_m": list(p.dimensions),
                "xyz_m": _list(p.xyz),
                "quat_xyzw": _list(p.quat_xyzw),
            }
            if p.kind == "mesh":
                part.update(vertices=len(p.vertices), triangles=len(p.triangles))
            parts.append(part)
        obstacles.append(SceneObstacle(id=o.id, frame=o.frame, visual_only=o.visual_only, parts=parts))
    return Scene(
        robot_name=value.robot_name,
        base_frame=value.base_frame,
        revision=value.revision,
        obstacles=obstacles,
        joint_names=list(value.joint_names),
        positions_rad=_list(value.positions),
    )


def scene_change(value: t.SceneChange) -> SceneChange:
    return SceneChange(object_ids=list(value.object_ids), revision=value.revision)


def feedback(value: t.Feedback) -> Feedback:
    return Feedback(
        stage=value.stage,
        progress=value.progress,
        tracking_error_rad=value.tracking_error,
        joint_names=list(value.joint_names),
        positions_rad=_list(value.positions),
        detail=value.detail,
    )


def trajectory(value: t.Trajectory) -> dict[str, Any]:
    return {
        "joint_names": list(value.joint_names),
        "times_s": _list(value.times),
        "positions_rad": _list(value.positions),
        "velocities_rad_s": _list(value.velocities),
        "accelerations_rad_s2": _list(value.accelerations),
    }


def result(value: Any, include_trajectory: bool = False) -> dict[str, Any]:
    """A job's result (a client library result dataclass) as JSON; a trajectory's samples only when asked."""
    if isinstance(value, t.PlanResult):
        return {
            "joint_names": list(value.joint_names),
            "path_rad": _list(value.path),
            "key_point_indices": list(value.key_point_indices),
            "planner": value.planner,
            "planning_time_s": value.planning_time,
            "length_rad": value.length,
        }
    if isinstance(value, t.MoveResult):
        out = {
            "joint_names": list(value.joint_names),
            "path_rad": _list(value.path),
            "planner": value.planner,
            "trajectory_generator": value.trajectory_generator,
            "controller": value.controller,
            "planning_time_s": value.planning_time,
            "timing_time_s": value.timing_time,
            "duration_s": value.duration,
            "execution_time_s": value.execution_time,
            "final_joint_names": list(value.final_joint_names),
            "final_positions_rad": _list(value.final_positions),
            "final_error_rad": value.final_error,
            "plan_only": value.plan_only,
            "trajectory_samples": int(value.trajectory.times.size),
        }
        if include_trajectory:
            out["trajectory"] = trajectory(value.trajectory)
        return out
    if isinstance(value, t.ExecuteResult):
        return {
            "controller": value.controller,
            "final_joint_names": list(value.final_joint_names),
            "final_positions_rad": _list(value.final_positions),
            "final_error_rad": value.final_error,
            "max_tracking_error_rad": value.max_tracking_error,
            "execution_time_s": value.execution_time,
        }
    if isinstance(value, t.FreeMotionResult):
        return {
            "final_joint_names": list(value.final_joint_names),
            "final_positions_rad": _list(value.final_positions),
            "final_error_rad": value.final_error,
        }
    return {"value": str(value)}
