"""The robot component's last check of streamed set-points."""

import math

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.safety import check_command

JOINTS = ("a1", "a2", "a3")
LOWER, UPPER = np.full(3, -1.0), np.full(3, 1.0)
VMAX, AMAX = np.full(3, 2.0), np.full(3, 4.0)


def check(names=(), q=(0.1, 0.2, 0.3), v=(1.0, 1.0, 1.0), a=()):
    return check_command(list(names), list(q), list(v), list(a), JOINTS, LOWER, UPPER, VMAX, AMAX)


def test_a_good_command_comes_back_in_the_robots_order_with_default_accelerations():
    q, v, a = check(names=("a3", "a1", "a2"), q=(0.3, 0.1, 0.2), v=(1.5, 0.5, 1.0))
    assert np.allclose(q, [0.1, 0.2, 0.3]) and np.allclose(v, [0.5, 1.0, 1.5]) and np.allclose(a, AMAX)


@pytest.mark.parametrize(
    "fields, code, text",
    [
        (dict(q=(1.5, 0.0, 0.0)), ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 1.5000"),
        (dict(v=(1.0, 2.5, 1.0)), ErrorCode.JOINT_LIMITS_VIOLATED, "speed of a2"),
        (dict(v=(1.0, 0.0, 1.0)), ErrorCode.JOINT_LIMITS_VIOLATED, "speed of a2"),
        (dict(a=(1.0, 1.0, 9.0)), ErrorCode.JOINT_LIMITS_VIOLATED, "acceleration of a3"),
        (dict(q=(math.nan, 0.0, 0.0)), ErrorCode.INVALID_JOINT_VALUES, "not finite"),
        (dict(names=("a1", "a2", "x")), ErrorCode.INVALID_JOINT_NAMES, "every active joint"),
        (dict(q=(0.0, 0.0)), ErrorCode.INVALID_JOINT_VALUES, "2 positions"),
    ],
)
def test_a_bad_command_is_refused_with_the_joint_and_the_limit(fields, code, text):
    with pytest.raises(SarathiError) as caught:
        check(**fields)
    assert caught.value.code == code and text in caught.value.message and caught.value.hint
