"""The framework's one error code and its exception hierarchy.

`ErrorCode` mirrors ``sarathi_msgs/ErrorCode`` value for value, so that core code
can raise and test errors without importing ROS. Every `SarathiError` carries a
code, a message saying what went wrong and a hint saying how to put it right.
"""

from __future__ import annotations

import enum


class ErrorCode(enum.IntEnum):
    """Framework-wide error codes (values equal sarathi_msgs/ErrorCode constants)."""

    UNDEFINED = 0
    SUCCESS = 1
    FAILURE = 99999
    INVALID_REQUEST = -1
    INVALID_JOINT_NAMES = -2
    INVALID_JOINT_VALUES = -3
    JOINT_LIMITS_VIOLATED = -4
    INVALID_LINK_NAME = -5
    INVALID_FRAME = -6
    INVALID_SCENE = -7
    INVALID_PARAMETER = -8
    NOT_READY = -20
    NOT_AVAILABLE = -21
    UNKNOWN_PLUGIN = -22
    PLUGIN_LOAD_FAILED = -23
    BUSY = -24
    TIMEOUT = -25
    CANCELLED = -26
    PREEMPTED = -27
    COMPONENT_CRASHED = -28
    FAULT_ACTIVE = -29
    PLANNING_FAILED = -40
    NO_IK_SOLUTION = -41
    START_STATE_IN_COLLISION = -42
    GOAL_IN_COLLISION = -43
    PATH_IN_COLLISION = -44
    SCENE_CHANGED = -45
    UNREACHABLE = -46
    TRAJECTORY_GENERATION_FAILED = -60
    CONTROL_FAILED = -80
    TRACKING_ERROR = -81
    ROBOT_STUCK = -82
    GRIPPER_MOVED = -83
    COMMUNICATION_LOST = -84
    ROBOT_ERROR = -85
    GOAL_TOLERANCE_VIOLATED = -86


class SarathiError(Exception):
    """Root of every error the framework raises on purpose.

    Args:
        message: what went wrong, in one sentence.
        hint: how the user can put it right (may be empty).
        code: the framework error code; subclasses set a default.
    """

    default_code: ErrorCode = ErrorCode.FAILURE

    def __init__(self, message: str, hint: str = "", code: ErrorCode | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.hint = hint
        self.code = ErrorCode(code) if code is not None else self.default_code

    def __str__(self) -> str:
        return f"{self.message} (hint: {self.hint})" if self.hint else self.message


class InvalidRequestError(SarathiError):
    default_code = ErrorCode.INVALID_REQUEST


class ParameterError(SarathiError):
    default_code = ErrorCode.INVALID_PARAMETER


class ConfigError(SarathiError):
    """A system config file that cannot be used."""

    default_code = ErrorCode.INVALID_REQUEST


class PluginError(SarathiError):
    """A plugin that is unknown, broken or incompatible."""

    default_code = ErrorCode.PLUGIN_LOAD_FAILED


class NotReadyError(SarathiError):
    default_code = ErrorCode.NOT_READY


class NotAvailableError(SarathiError):
    """A capability the loaded plugin does not (yet) provide."""

    default_code = ErrorCode.NOT_AVAILABLE


class BusyError(SarathiError):
    default_code = ErrorCode.BUSY


class FaultActiveError(NotReadyError):
    """A fault is latched (e.g. a lost link); reset it before asking again."""

    default_code = ErrorCode.FAULT_ACTIVE


class LimitError(InvalidRequestError):
    """A position, velocity or acceleration beyond the robot's limits."""

    default_code = ErrorCode.JOINT_LIMITS_VIOLATED


class InvalidSceneError(InvalidRequestError):
    """A scene file or object that cannot be read."""

    default_code = ErrorCode.INVALID_SCENE


class SarathiTimeout(SarathiError):
    """No answer, or no result, within the time allowed."""

    default_code = ErrorCode.TIMEOUT


class CancelledError(SarathiError):
    """The goal was cancelled (by its client) or preempted; the robot was stopped."""

    default_code = ErrorCode.CANCELLED


class PlanningError(SarathiError):
    """No path: the planner failed, the goal is unreachable, or the scene changed under it."""

    default_code = ErrorCode.PLANNING_FAILED


class IKError(PlanningError):
    """No joint values within the limits reach a Cartesian key point."""

    default_code = ErrorCode.NO_IK_SOLUTION


class CollisionError(PlanningError):
    """The start, the goal or the path is in collision."""

    default_code = ErrorCode.PATH_IN_COLLISION


class TrajectoryError(SarathiError):
    """The path could not be timed."""

    default_code = ErrorCode.TRAJECTORY_GENERATION_FAILED


class ControlError(SarathiError):
    """The motion failed: tracking error, robot stuck or in error, gripper moved, tolerance missed."""

    default_code = ErrorCode.CONTROL_FAILED


class CommunicationError(SarathiError):
    """A link is down: the robot's (COMMUNICATION_LOST) or a component that went away mid-request."""

    default_code = ErrorCode.COMMUNICATION_LOST


#: the class of exception each error code raises (codes not listed: SarathiError itself)
ERROR_CLASSES: dict[ErrorCode, type[SarathiError]] = {
    ErrorCode.INVALID_REQUEST: InvalidRequestError,
    ErrorCode.INVALID_JOINT_NAMES: InvalidRequestError,
    ErrorCode.INVALID_JOINT_VALUES: InvalidRequestError,
    ErrorCode.INVALID_LINK_NAME: InvalidRequestError,
    ErrorCode.INVALID_FRAME: InvalidRequestError,
    ErrorCode.JOINT_LIMITS_VIOLATED: LimitError,
    ErrorCode.INVALID_SCENE: InvalidSceneError,
    ErrorCode.INVALID_PARAMETER: ParameterError,
    ErrorCode.NOT_READY: NotReadyError,
    ErrorCode.COMPONENT_CRASHED: NotReadyError,
    ErrorCode.FAULT_ACTIVE: FaultActiveError,
    ErrorCode.NOT_AVAILABLE: NotAvailableError,
    ErrorCode.UNKNOWN_PLUGIN: PluginError,
    ErrorCode.PLUGIN_LOAD_FAILED: PluginError,
    ErrorCode.BUSY: BusyError,
    ErrorCode.TIMEOUT: SarathiTimeout,
    ErrorCode.CANCELLED: CancelledError,
    ErrorCode.PREEMPTED: CancelledError,
    ErrorCode.PLANNING_FAILED: PlanningError,
    ErrorCode.UNREACHABLE: PlanningError,
    ErrorCode.SCENE_CHANGED: PlanningError,
    ErrorCode.NO_IK_SOLUTION: IKError,
    ErrorCode.START_STATE_IN_COLLISION: CollisionError,
    ErrorCode.GOAL_IN_COLLISION: CollisionError,
    ErrorCode.PATH_IN_COLLISION: CollisionError,
    ErrorCode.TRAJECTORY_GENERATION_FAILED: TrajectoryError,
    ErrorCode.CONTROL_FAILED: ControlError,
    ErrorCode.TRACKING_ERROR: ControlError,
    ErrorCode.ROBOT_STUCK: ControlError,
    ErrorCode.GRIPPER_MOVED: ControlError,
    ErrorCode.ROBOT_ERROR: ControlError,
    ErrorCode.GOAL_TOLERANCE_VIOLATED: ControlError,
    ErrorCode.COMMUNICATION_LOST: CommunicationError,
}


def error_for(code: int, message: str, hint: str = "") -> SarathiError:
    """The exception for an error code received from the framework (an unknown value: FAILURE)."""
    try:
        known = ErrorCode(code)
    except ValueError:
        known, message = ErrorCode.FAILURE, f"{message} (error code {code})"
    return ERROR_CLASSES.get(known, SarathiError)(message, hint, known)
