"""The client library's key point and obstacle helpers and its argument checks (no ROS graph):
what is refused before anything is sent, and the exception each error code raises."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sarathi_core.client import types as t
from sarathi_core.framework import errors
from sarathi_core.framework.errors import ErrorCode, InvalidRequestError, InvalidSceneError

HOME = [0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0]


def test_joint_key_points_hold_read_only_arrays_of_their_values():
    point = t.joint(HOME, names=("a1", "a2", "a3", "a4", "a5", "a6"), tolerance=0.01)
    assert point.positions.dtype == float and point.positions.tolist() == HOME
    assert point.names == ("a1", "a2", "a3", "a4", "a5", "a6") and point.tolerance == 0.01
    with pytest.raises(ValueError):
        point.positions[0] = 1.0  # results and requests cannot be changed behind our back
    assert t.joint(np.array(HOME)).positions.tolist() == HOME


@pytest.mark.parametrize(
    "values, names, says",
    [
        ([0.0, float("nan"), 1.0], (), "value 2 is nan"),
        ([0.0, float("inf")], (), "value 2 is inf"),
        ([], (), "non-empty"),
        ([[0.0, 1.0]], (), "flat list"),
        (["a", 1.0], (), "must be numbers"),
        ("0,1,2", (), "sequence of numbers"),
        ([0.0, 1.0], ("a1",), "1 joint names but 2 values"),
        ([0.0, 1.0], ("a1", "a1"), "named twice"),
        ([0.0], "a1", "list of non-empty strings"),
    ],
)
def test_bad_joint_values_or_names_are_refused_with_a_hint(values, names, says):
    with pytest.raises(InvalidRequestError) as caught:
        t.joint(values, names)
    assert says in caught.value.message and caught.value.hint
    assert caught.value.code in (ErrorCode.INVALID_JOINT_VALUES, ErrorCode.INVALID_JOINT_NAMES)


def test_pose_key_points_default_to_no_rotation_and_normalise_a_nearly_unit_quaternion():
    point = t.pose([0.5, 0.0, 0.6], link="tcp", frame="base_link")
    assert point.xyz.tolist() == [0.5, 0.0, 0.6] and point.quat_xyzw.tolist() == [0, 0, 0, 1]
    turned = t.pose([0.5, 0.0, 0.6], [0.7071, 0.0, 0.0, 0.7071])
    assert np.linalg.norm(turned.quat_xyzw) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    "xyz, quat, says",
    [
        ([0.5, 0.0], (0, 0, 0, 1), "has 2 values; it takes 3"),
        ([0.5, 0.0, float("nan")], (0, 0, 0, 1), "is nan"),
        ([0.5, 0.0, 0.6], (0, 0, 1), "has 3 values; it takes 4"),
        ([0.5, 0.0, 0.6], (0, 0, 0, 0), "not a unit quaternion"),
        ([0.5, 0.0, 0.6], (0, 0, 0, 2), "norm 2"),
    ],
)
def test_bad_poses_are_refused(xyz, quat, says):
    with pytest.raises(InvalidRequestError) as caught:
        t.pose(xyz, quat)
    assert says in caught.value.message and caught.value.hint


def test_a_request_takes_helpers_or_plain_lists_and_refuses_mixed_lengths():
    points = t.key_points([HOME, t.pose([0.5, 0.0, 0.6]), t.joint(HOME[:2], names=("a1", "a2"))])
    assert isinstance(points[0], t.JointKeyPoint) and isinstance(points[1], t.PoseKeyPoint)
    with pytest.raises(InvalidRequestError, match="at least one key point"):
        t.key_points([])
    with pytest.raises(InvalidRequestError, match="different lengths"):
        t.key_points([HOME, HOME[:5]])
    with pytest.raises(InvalidRequestError, match="key point 2 is a dict"):
        t.key_points([HOME, {"a1": 0.0}])
    assert t.start_state(None) is None and t.start_state(HOME).positions.tolist() == HOME
    with pytest.raises(InvalidRequestError, match="not a pose"):
        t.start_state(t.pose([0.5, 0.0, 0.6]))


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), float("inf"), "0.5", True, None])
def test_scaling_outside_0_1_is_refused(value):
    with pytest.raises(InvalidRequestError) as caught:
        t.check_scaling(value, "velocity_scaling")
    assert "outside [0, 1]" in caught.value.message and "default" in caught.value.hint


def test_scaling_and_times_within_range_pass():
    assert t.check_scaling(0, "s") == 0.0 and t.check_scaling(1, "s") == 1.0
    assert t.check_non_negative(2, "planning_time") == 2.0
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(InvalidRequestError, match="not a number >= 0"):
            t.check_non_negative(bad, "planning_time")


def test_paths_are_n_by_dof_finite_arrays():
    path = t.waypoints([HOME, HOME], ("a1", "a2", "a3", "a4", "a5", "a6"))
    assert path.shape == (2, 6) and not path.flags.writeable
    for bad, says in (([HOME, HOME[:5]], "rows of numbers"), ([], "shape (n, dof)"), ([[0.0, float("nan")]], "is nan")):
        with pytest.raises(InvalidRequestError, match=says.replace("(", r"\(").replace(")", r"\)")):
            t.waypoints(bad)
    with pytest.raises(InvalidRequestError, match="2 joint names but 6 values"):
        t.waypoints([HOME], ("a1", "a2"))


def test_obstacle_helpers_check_names_sizes_and_ids():
    crate = t.box("crate", [0.1, 0.2, 0.3], [0.5, -0.2, 0.1])
    assert crate.id == "crate" and crate.parts[0].kind == "box" and crate.parts[0].dimensions == (0.1, 0.2, 0.3)
    assert t.cylinder("post", 0.05, 0.8, [0.4, 0.4, 0.4]).parts[0].dimensions == (0.05, 0.8)
    assert t.sphere("ball", 0.1, [0.3, 0, 0.3]).parts[0].dimensions == (0.1,)
    for make, says in (
        (lambda: t.box("", [0.1] * 3, [0] * 3), "needs a name"),
        (lambda: t.box("b", [0.1, 0.0, 0.1], [0] * 3), "must be > 0 m"),
        (lambda: t.box("b", [0.1, 0.1], [0] * 3), "takes 3"),
        (lambda: t.sphere("s", float("nan"), [0] * 3), "is nan"),
    ):
        with pytest.raises(InvalidSceneError, match=says):
            make()
    assert t.obstacles(crate) == (crate,)
    with pytest.raises(InvalidSceneError, match="share an id"):
        t.obstacles([crate, crate])
    with pytest.raises(InvalidSceneError, match="not an obstacle"):
        t.obstacles(["crate"])


def test_each_error_code_raises_its_subclass_with_the_message_and_hint():
    expected = {
        ErrorCode.NO_IK_SOLUTION: errors.IKError,
        ErrorCode.GOAL_IN_COLLISION: errors.CollisionError,
        ErrorCode.PATH_IN_COLLISION: errors.CollisionError,
        ErrorCode.PLANNING_FAILED: errors.PlanningError,
        ErrorCode.JOINT_LIMITS_VIOLATED: errors.LimitError,
        ErrorCode.BUSY: errors.BusyError,
        ErrorCode.TIMEOUT: errors.SarathiTimeout,
        ErrorCode.CANCELLED: errors.CancelledError,
        ErrorCode.COMMUNICATION_LOST: errors.CommunicationError,
        ErrorCode.NOT_READY: errors.NotReadyError,
        ErrorCode.FAULT_ACTIVE: errors.FaultActiveError,
        ErrorCode.TRACKING_ERROR: errors.ControlError,
        ErrorCode.INVALID_JOINT_VALUES: errors.InvalidRequestError,
        ErrorCode.FAILURE: errors.SarathiError,
    }
    for code, cls in expected.items():
        error = errors.error_for(int(code), "what went wrong", "how to fix it")
        assert type(error) is cls and error.code == code
        assert str(error) == "what went wrong (hint: how to fix it)"
    assert isinstance(errors.error_for(ErrorCode.NO_IK_SOLUTION, "m"), errors.PlanningError)
    assert isinstance(errors.error_for(ErrorCode.FAULT_ACTIVE, "m"), errors.NotReadyError)
    unknown = errors.error_for(-999, "odd")
    assert type(unknown) is errors.SarathiError and "-999" in unknown.message
    assert all(
        code in errors.ERROR_CLASSES
        for code in ErrorCode
        if code not in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS, ErrorCode.FAILURE)
    )
