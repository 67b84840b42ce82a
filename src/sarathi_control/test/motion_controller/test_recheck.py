"""What the motion controller makes of the path planner's /sarathi/check_path answer before it moves."""

from __future__ import annotations

import pytest

from sarathi_control.motion_controller.node import recheck_refusal
from sarathi_core.framework.errors import ErrorCode
from sarathi_msgs.msg import ErrorCode as ErrorCodeMsg


def answer(code: ErrorCode, message: str = "", hint: str = "") -> ErrorCodeMsg:
    return ErrorCodeMsg(val=int(code), message=message, hint=hint)


def test_a_free_path_passes():
    assert recheck_refusal(answer(ErrorCode.SUCCESS)) is None


@pytest.mark.parametrize(
    "code, message",
    [
        (ErrorCode.PATH_IN_COLLISION, "the edge from point 2 to 3 of 4 is not free: link_6 touches block at 40% of it"),
        (ErrorCode.START_STATE_IN_COLLISION, "the start is in collision: link_6 touches block"),
    ],
)
def test_a_path_the_scene_blocks_is_in_collision(code, message):
    refused = recheck_refusal(answer(code, message))
    assert refused.code == ErrorCode.PATH_IN_COLLISION and "link_6 touches block" in refused.message
    assert "plan again" in refused.hint


def test_a_path_that_could_not_be_checked_keeps_the_planners_code_and_hint():
    refused = recheck_refusal(answer(ErrorCode.NOT_READY, "no scene is set", "load one with /sarathi/set_scene"))
    assert refused.code == ErrorCode.NOT_READY and "no scene is set" in refused.message
    assert refused.hint == "load one with /sarathi/set_scene"
    limits = recheck_refusal(answer(ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 4.0 rad"))
    assert limits.code == ErrorCode.JOINT_LIMITS_VIOLATED and "recheck_path" in limits.hint
