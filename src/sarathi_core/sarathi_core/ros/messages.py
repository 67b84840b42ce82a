"""Conversions between the framework's core types and sarathi_msgs."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from lifecycle_msgs.msg import State
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.status import Activity, ComponentState, LastError
from sarathi_core.framework.trajectory import Trajectory
from sarathi_msgs.msg import ComponentStatus
from sarathi_msgs.msg import ErrorCode as ErrorCodeMsg
from sarathi_msgs.srv import CheckPath


def check_path_request(joint_names, points) -> CheckPath.Request:
    """A /sarathi/check_path request for `points` (n, dof), rad, in the order of `joint_names`, start first."""
    return CheckPath.Request(
        path=JointTrajectory(
            joint_names=list(joint_names),
            points=[JointTrajectoryPoint(positions=[float(v) for v in q]) for q in points],
        )
    )


def error_msg(code: ErrorCode = ErrorCode.SUCCESS, message: str = "", hint: str = "") -> ErrorCodeMsg:
    return ErrorCodeMsg(val=int(code), message=message, hint=hint)


def error_from_exception(exc: BaseException) -> ErrorCodeMsg:
    """An ErrorCode message for any exception; unexpected ones are labelled internal."""
    if isinstance(exc, SarathiError):
        return error_msg(exc.code, exc.message, exc.hint)
    return error_msg(
        ErrorCode.FAILURE,
        f"internal error: {type(exc).__name__}: {exc}",
        "this is a bug in Sarathi or a plugin; the component's log has the traceback",
    )


def last_error_msg(error: LastError) -> ErrorCodeMsg:
    return error_msg(error.code, error.message, error.hint)


def status_msg(state: ComponentState, node: str, lifecycle: tuple[int, str], stamp: Time) -> ComponentStatus:
    return ComponentStatus(
        name=state.name,
        node=node,
        stamp=stamp,
        lifecycle_state=State(id=lifecycle[0], label=lifecycle[1]),
        plugin_group=state.plugin_group,
        plugin=state.plugin,
        plugin_version=state.plugin_version,
        plugin_loaded=state.plugin_loaded,
        available_plugins=list(state.available_plugins),
        activity=int(state.activity),
        activity_detail=state.detail,
        active_goal_id=state.active_goal_id,
        last_error=last_error_msg(state.last_error),
        values=[KeyValue(key=k, value=str(v)) for k, v in state.values.items()],
    )


def diagnostic_status(status: ComponentStatus) -> DiagnosticStatus:
    """One /diagnostics entry for a component's status."""
    if status.activity == Activity.ERROR:
        level, message = DiagnosticStatus.ERROR, status.last_error.message or status.activity_detail
    elif status.lifecycle_state.label != "active":
        level, message = DiagnosticStatus.WARN, f"{status.lifecycle_state.label}"
    else:
        level = DiagnosticStatus.OK
        message = "busy: " + status.activity_detail if status.activity == Activity.BUSY else "idle"
    values = [
        KeyValue(key="lifecycle_state", value=status.lifecycle_state.label),
        KeyValue(key="plugin", value=status.plugin),
        KeyValue(key="plugin_loaded", value=str(status.plugin_loaded)),
    ]
    if status.last_error.hint:
        values.append(KeyValue(key="hint", value=status.last_error.hint))
    return DiagnosticStatus(
        level=level,
        name=f"sarathi: {status.name}",
        message=message,
        hardware_id=status.node,
        values=values + list(status.values),
    )


ACTIVITY_NAMES = {a.value: a.name.lower() for a in Activity}


def trajectory_msg(trajectory: Trajectory, joint_names: list[str], frame_id: str, stamp) -> JointTrajectory:
    """A JointTrajectory with positions, velocities, accelerations and times of `trajectory`."""
    msg = JointTrajectory(joint_names=list(joint_names))
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    nanoseconds = np.rint(trajectory.times * 1e9).astype(np.int64)
    msg.points = [
        JointTrajectoryPoint(
            positions=q,
            velocities=v,
            accelerations=a,
            time_from_start=Duration(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000)),
        )
        for q, v, a, ns in zip(
            trajectory.positions.tolist(),
            trajectory.velocities.tolist(),
            trajectory.accelerations.tolist(),
            nanoseconds.tolist(),
        )
    ]
    return msg
