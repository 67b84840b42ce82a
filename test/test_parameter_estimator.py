"""The parameter estimator on the simulator: the payload from the measured joint torques.

Unloaded, the robot's own Pinocchio model explains the simulator's torques at rest (mass about
0 kg, residual far below a N m); with 2 kg attached at a known offset on the flange
(/sarathi_sim/inject_fault attach_payload) and the arm held still in a few poses, the published
mass is within 5 % and the centre of mass within 5 mm on every axis.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from std_srvs.srv import Trigger

from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import ErrorCode, PayloadEstimate
from sarathi_msgs.srv import InjectFault
from sarathi_sim.ports import free_udp_ports
from test_robot import HOME, joint_goal, sim_config

pytestmark = pytest.mark.system
MASS_KG = 2.0
OFFSET_M = [0.05, -0.03, 0.10]  # flange frame
POSES = [[0.3, -1.3, 1.6, 0.8, 0.6, 0.5], [-0.4, -1.6, 1.9, -1.0, 1.2, -0.8], [0.5, -1.0, 1.2, 1.5, -0.7, 2.0]]
REST_S = 1.0  # held still at each pose


def stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def config(arm: int, hand: int) -> str:
    estimator = "  parameter_estimator:\n    parameters: {window_s: 30.0, publish_rate_hz: 2.0}\n"
    return sim_config(arm, hand, ", velocity_scaling: 0.6", components=estimator, name="payload-test")


def goto(client, target) -> None:
    _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(target))
    assert response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message


def estimate_after(estimates: list, t_s: float, timeout: float = 5.0) -> PayloadEstimate:
    """The first estimate whose newest sample is later than `t_s` (the robot's clock, s)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        later = [m for _, m in estimates if stamp(m) > t_s]
        if later:
            return later[0]
        time.sleep(0.05)
    raise AssertionError(f"no payload estimate after {t_s:.3f} s; last: {estimates[-1][1] if estimates else None}")


def test_the_payload_is_estimated_from_the_joint_torques(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    assert "3/3 components active" in up.output, up.output
    estimates = client.record(PayloadEstimate, "/sarathi/payload_estimate")
    now = lambda: client.node.get_clock().now().nanoseconds * 1e-9  # noqa: E731  (the robot's clock)

    # unloaded: the model explains the torques (only the rest poses count; the window is reset first)
    goto(client, HOME)
    assert client.call(Trigger, "/sarathi/parameter_estimator/reset", Trigger.Request()).success
    time.sleep(REST_S)
    unloaded = estimate_after(estimates, now() - 0.3)
    assert abs(unloaded.mass) < 0.02, unloaded  # 1 % of the payload to come
    assert unloaded.residual_rms < 0.01 and not any(unloaded.com_observable), unloaded
    answer = client.call(Trigger, "/sarathi/parameter_estimator/estimate_payload", Trigger.Request())
    assert answer.success and "no centre of mass" in answer.message, answer.message

    # 2 kg at a known offset: the mass at once, the centre of mass as the flange turns
    attached = client.call(
        InjectFault,
        "/sarathi_sim/inject_fault",
        InjectFault.Request(fault="attach_payload", value=MASS_KG, vector=OFFSET_M),
    )
    assert attached.success, attached.message
    assert client.call(Trigger, "/sarathi/parameter_estimator/reset", Trigger.Request()).success
    time.sleep(REST_S)
    first = estimate_after(estimates, now() - 0.3)
    assert first.poses == 1 and abs(first.mass - MASS_KG) < 0.05 * MASS_KG, first
    assert list(first.com_observable) == [False, True, True], first  # at home the flange's x is vertical
    assert np.allclose(first.com[1:], OFFSET_M[1:], atol=0.005), first
    for target in POSES:
        goto(client, target)
        time.sleep(REST_S)
    final = estimate_after(estimates, now() - 0.3)
    answer = client.call(Trigger, "/sarathi/parameter_estimator/estimate_payload", Trigger.Request())
    assert answer.success and "kg" in answer.message, answer.message
    com_error_mm = np.round((np.array(final.com) - OFFSET_M) * 1e3, 3).tolist()
    com_std_mm = np.round(np.array(final.com_std) * 1e3, 3).tolist()
    print(
        f"unloaded: {unloaded.mass:+.2e} ± {unloaded.mass_std:.1e} kg, residual {unloaded.residual_rms:.2g} N m; "
        f"loaded: mass error {final.mass - MASS_KG:+.2e} ± {final.mass_std:.1e} kg, centre of mass error "
        f"{com_error_mm} ± {com_std_mm} mm, residual {final.residual_rms:.2g} N m; {answer.message}"
    )

    assert final.poses >= 1 + len(POSES) and final.samples > 20 * (1 + len(POSES)), final  # 50 Hz samples
    assert abs(final.mass - MASS_KG) < 0.05 * MASS_KG and final.mass_std < 0.05, final
    assert all(final.com_observable), final
    assert np.max(np.abs(np.array(final.com) - OFFSET_M)) < 0.005, final
    assert all(0.0 < s < 0.005 for s in final.com_std), final
    assert final.link == "flange" and not math.isnan(final.residual_rms)
