"""Drive a running Sarathi from Python (the thesis's libsarathi, section 5.7).

    from sarathi_core.client import Sarathi, joint, pose

    with Sarathi() as sarathi:                      # a system started with ./sarathi up
        done = sarathi.move_to(pose([0.553, -0.378, 0.439], [0.29, 0.939, -0.054, 0.176]),   # the tcp, m
                               joint([0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0]))             # rad
        print(done.planning_time, done.duration, done.final_error)      # s, s, rad

Every call blocks by default; ``wait=False`` returns an `ActionHandle`. Failures raise the
`SarathiError` subclass of their error code (``sarathi_core.framework.errors``), with the
framework's message and hint. Importing the key point and obstacle helpers does not load rclpy.
"""

from __future__ import annotations

from typing import Any

from sarathi_core.client.types import (
    ComponentInfo,
    ErrorInfo,
    ExecuteResult,
    Feedback,
    FreeMotionResult,
    IKResult,
    JointKeyPoint,
    LinkPose,
    MoveResult,
    Obstacle,
    Part,
    PlanResult,
    PoseKeyPoint,
    Position,
    Scene,
    SceneChange,
    SystemStatus,
    Trajectory,
    box,
    cylinder,
    joint,
    pose,
    sphere,
)
from sarathi_core.framework.errors import (
    BusyError,
    CancelledError,
    CollisionError,
    CommunicationError,
    ControlError,
    ErrorCode,
    FaultActiveError,
    IKError,
    InvalidRequestError,
    InvalidSceneError,
    LimitError,
    NotAvailableError,
    NotReadyError,
    ParameterError,
    PlanningError,
    PluginError,
    SarathiError,
    SarathiTimeout,
    TrajectoryError,
)

__all__ = [
    "Sarathi",
    "ActionHandle",
    "joint",
    "pose",
    "box",
    "sphere",
    "cylinder",
    "JointKeyPoint",
    "PoseKeyPoint",
    "Obstacle",
    "Part",
    "MoveResult",
    "PlanResult",
    "Trajectory",
    "ExecuteResult",
    "FreeMotionResult",
    "Position",
    "LinkPose",
    "IKResult",
    "Scene",
    "SceneChange",
    "SystemStatus",
    "ComponentInfo",
    "ErrorInfo",
    "Feedback",
    "ErrorCode",
    "SarathiError",
    "InvalidRequestError",
    "LimitError",
    "InvalidSceneError",
    "ParameterError",
    "NotReadyError",
    "FaultActiveError",
    "NotAvailableError",
    "PluginError",
    "BusyError",
    "SarathiTimeout",
    "CancelledError",
    "PlanningError",
    "IKError",
    "CollisionError",
    "TrajectoryError",
    "ControlError",
    "CommunicationError",
]


def __getattr__(name: str) -> Any:
    if name in ("Sarathi", "ActionHandle"):  # rclpy only when a connection is wanted
        from sarathi_core.client import sarathi

        return getattr(sarathi, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
