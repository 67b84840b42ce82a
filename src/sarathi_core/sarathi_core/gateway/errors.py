"""Sarathi's errors as HTTP answers: a status that fits the error code, and a JSON body with the
framework's code, message and hint (no FastAPI here: the app uses these)."""

from __future__ import annotations

from typing import Any

from sarathi_core.framework.errors import ErrorCode, SarathiError

#: HTTP status of each error code; a code not listed answers 500
HTTP_STATUS: dict[ErrorCode, int] = {
    # the request itself is wrong
    ErrorCode.INVALID_REQUEST: 400,
    ErrorCode.INVALID_JOINT_NAMES: 400,
    ErrorCode.INVALID_JOINT_VALUES: 400,
    ErrorCode.INVALID_LINK_NAME: 400,
    ErrorCode.INVALID_FRAME: 400,
    ErrorCode.INVALID_SCENE: 400,
    ErrorCode.INVALID_PARAMETER: 400,
    ErrorCode.UNKNOWN_PLUGIN: 400,
    # well-formed, but the robot or the scene cannot do it
    ErrorCode.JOINT_LIMITS_VIOLATED: 422,
    ErrorCode.PLANNING_FAILED: 422,
    ErrorCode.NO_IK_SOLUTION: 422,
    ErrorCode.START_STATE_IN_COLLISION: 422,
    ErrorCode.GOAL_IN_COLLISION: 422,
    ErrorCode.PATH_IN_COLLISION: 422,
    ErrorCode.UNREACHABLE: 422,
    ErrorCode.TRAJECTORY_GENERATION_FAILED: 422,
    # the system's state is in the way
    ErrorCode.BUSY: 409,
    ErrorCode.FAULT_ACTIVE: 409,
    ErrorCode.CANCELLED: 409,
    ErrorCode.PREEMPTED: 409,
    ErrorCode.SCENE_CHANGED: 409,
    # a component is not there, or did not answer
    ErrorCode.NOT_READY: 503,
    ErrorCode.NOT_AVAILABLE: 503,
    ErrorCode.COMPONENT_CRASHED: 503,
    ErrorCode.PLUGIN_LOAD_FAILED: 503,
    ErrorCode.COMMUNICATION_LOST: 503,
    ErrorCode.TIMEOUT: 504,
    # the motion itself failed
    ErrorCode.CONTROL_FAILED: 502,
    ErrorCode.TRACKING_ERROR: 502,
    ErrorCode.ROBOT_STUCK: 502,
    ErrorCode.GRIPPER_MOVED: 502,
    ErrorCode.ROBOT_ERROR: 502,
    ErrorCode.GOAL_TOLERANCE_VIOLATED: 502,
}


class GatewayError(SarathiError):
    """An error of the gateway's own (an unknown job or endpoint, a wrong token, a body too big),
    answered with `http_status`."""

    def __init__(self, message: str, hint: str = "", code: ErrorCode | None = None, http_status: int = 400) -> None:
        super().__init__(message, hint, code if code is not None else ErrorCode.INVALID_REQUEST)
        self.http_status = http_status


def http_status(error: SarathiError) -> int:
    """The HTTP status that answers `error`."""
    if isinstance(error, GatewayError):
        return error.http_status
    return HTTP_STATUS.get(error.code, 500)


def error_body(code: ErrorCode | int, message: str, hint: str = "", status: int | None = None) -> dict[str, Any]:
    """The JSON body of every error answer: ``{"code", "code_name", "message", "hint", "status"}``."""
    try:
        name = ErrorCode(code).name
    except ValueError:
        name = "UNKNOWN"
    body: dict[str, Any] = {"code": int(code), "code_name": name, "message": message, "hint": hint}
    if status is not None:
        body["status"] = status
    return body


def body_of(error: SarathiError) -> tuple[int, dict[str, Any]]:
    """(status, body) of a raised `SarathiError`."""
    status = http_status(error)
    return status, error_body(error.code, error.message, error.hint, status)
