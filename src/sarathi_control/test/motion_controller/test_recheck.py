"""What the motion controller makes of the path planner's answer when it re-checks a path before moving."""

from __future__ import annotations

import pytest
from sarathi_msgs.msg import ErrorCode as ErrorCodeMsg

from sarathi_control.motion_controller.node import recheck_refusal
from sarathi_core.framework.errors import ErrorCode


def answer(code: ErrorCode, message: str = "", hint: str = "") -> ErrorCodeMsg:
    return ErrorCodeMsg(val=int(code), message=message, hint=hint)


def test_a_free_path_passes():
    assert recheck_refusal(answer(ErrorCode.SUCCESS), complete=True) is None


@pytest.mark.parametrize("code, message, says", [
    (ErrorCode.SUCCESS, "", "no longer free"),                       # the planner had to add waypoints
    (ErrorCode.TIMEOUT, "no path within 0.00 s", "no longer free"),
    (ErrorCode.GOAL_IN_COLLISION, "key point 2: link_6 touches block", "link_6 touches block"),
])
def test_a_path_the_scene_blocks_is_in_collision(code, message, says):
    refused = recheck_refusal(answer(code, message), complete=False)
    assert refused.code == ErrorCode.PATH_IN_COLLISION and says in refused.message and "plan again" in refused.hint


def test_a_path_that_could_not_be_checked_keeps_the_planners_code_and_hint():
    refused = recheck_refusal(answer(ErrorCode.NOT_READY, "no scene is set", "load one with /sarathi/set_scene"),
                              complete=False)
    assert refused.code == ErrorCode.NOT_READY and "no scene is set" in refused.message
    assert refused.hint == "load one with /sarathi/set_scene"
    limits = recheck_refusal(answer(ErrorCode.JOINT_LIMITS_VIOLATED, "a1 = 4.0 rad"), complete=False)
    assert limits.code == ErrorCode.JOINT_LIMITS_VIOLATED and "recheck_path" in limits.hint
