"""The estimator on the simulator with encoder noise: /sarathi/joint_estimate at the joint-state rate,
closer to the simulator's ground truth than the raw /joint_states, with sound variances, and the
samples lost on a lossy link counted."""

from __future__ import annotations

import time

import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import ErrorCode, JointEstimate
from sarathi_sim.ports import free_udp_ports
from test_robot import HOME, joint_goal, sim_config

pytestmark = pytest.mark.system
NOISE_RAD = 0.001
STREAM = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
ARM = ["a1", "a2", "a3", "a4", "a5", "a6"]


def config(arm: int, hand: int) -> str:
    estimator = f"  estimator:\n    parameters: {{kalman.measurement_noise_rad: {NOISE_RAD}}}\n"  # default plugin
    text = sim_config(arm, hand, components=estimator, name="estimator-test")
    assert "encoder_noise_rad:=0.00002" in text
    return text.replace("encoder_noise_rad:=0.00002", f"encoder_noise_rad:={NOISE_RAD}")


def stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def arm_columns(msg) -> list[int]:
    return [list(msg.name).index(n) for n in ARM]


def errors_from_truth(samples: list, truth: list) -> tuple[np.ndarray, np.ndarray]:
    """Arm position errors of `samples` (stamped messages with .position) against the ground truth
    carried to each sample's stamp with its velocity (the truth arrives at 100 Hz), (m, 6) rad, and
    the largest true joint speed at each, (m,) rad/s."""
    t_truth = np.array([stamp(m) for m in truth])
    columns = arm_columns(truth[0])
    q_truth = np.array([[m.position[c] for c in columns] for m in truth])
    v_truth = np.array([[m.velocity[c] for c in columns] for m in truth])
    columns = arm_columns(samples[0])
    errors, speeds = [], []
    for msg in samples:
        t = stamp(msg)
        k = int(np.argmin(np.abs(t_truth - t)))
        if abs(t_truth[k] - t) <= 0.006:
            errors.append(np.array([msg.position[c] for c in columns]) - (q_truth[k] + v_truth[k] * (t - t_truth[k])))
            speeds.append(np.max(np.abs(v_truth[k])))
    return np.array(errors), np.array(speeds)


def rms(errors: np.ndarray) -> float:
    return float(np.sqrt(np.mean(errors**2)))


def test_the_estimate_is_closer_to_ground_truth_than_the_raw_joint_states(system, client):
    arm, hand = free_udp_ports(2)
    up = system(config(arm, hand))
    assert "3/3 components active" in up.output, up.output
    raw = client.record(JointState, "/joint_states", STREAM)
    estimates = client.record(JointEstimate, "/sarathi/joint_estimate", STREAM)
    truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
    deadline = time.monotonic() + 10.0
    while not (raw and estimates and truth) and time.monotonic() < deadline:  # every recorder matched
        time.sleep(0.05)
    time.sleep(1.0)  # at rest, then two moves
    for target in (HOME, [0.4, -1.3, 1.7, 0.3, 1.0, -0.5]):
        _, response = client.send_goal(GotoPosition, "/sarathi/goto_position", joint_goal(target, scaling=0.3))
        assert response.result.error_code.val == ErrorCode.SUCCESS, response.result.error_code.message
    time.sleep(1.0)
    began, ended = max(stamp(s[0][1]) for s in (raw, estimates, truth)), stamp(raw[-1][1])
    window = lambda samples: [m for _, m in samples if began <= stamp(m) <= ended - 0.05]  # noqa: E731
    raw_msgs, estimate_msgs, truth_msgs = window(raw), window(estimates), window(truth)
    assert len(raw_msgs) > 500 and len(truth_msgs) > 100

    # about the joint-state rate: one estimate per raw sample
    assert len(estimate_msgs) >= 0.95 * len(raw_msgs), (len(estimate_msgs), len(raw_msgs))
    assert 0.003 < np.median(np.diff([stamp(m) for m in estimate_msgs])) < 0.006
    assert {m.estimator for m in estimate_msgs} == {"kalman"}
    assert list(estimate_msgs[-1].name) == list(raw_msgs[-1].name)

    # closer to the truth, at rest and while moving (there the stamps' error, speed x the receipt
    # delay, is in both alike: a filter cannot undo it, but it must not lag behind either)
    raw_error, raw_speed = errors_from_truth(raw_msgs, truth_msgs)
    estimate_error, speed = errors_from_truth(estimate_msgs, truth_msgs)
    for speeds in (raw_speed, speed):
        assert np.sum(speeds < 0.01) > 200 and np.sum(speeds > 0.1) > 200  # at rest and moving, each > 0.8 s
    raw_rest, raw_moving = rms(raw_error[raw_speed < 0.01]), rms(raw_error[raw_speed > 0.1])
    rest, moving = rms(estimate_error[speed < 0.01]), rms(estimate_error[speed > 0.1])
    assert 0.8 * NOISE_RAD < raw_rest < 1.25 * NOISE_RAD, raw_rest  # the encoders are noisy
    assert rest < 0.8 * raw_rest, (rest, raw_rest)
    assert moving < raw_moving, (moving, raw_moving)

    # confidence: positive and finite, the position's below the measurement noise's
    for field in ("position_variance", "velocity_variance", "acceleration_variance"):
        values = np.array([list(getattr(m, field)) for m in estimate_msgs])
        assert np.all(np.isfinite(values)) and np.all(values > 0.0), field
    position_variance = np.array([m.position_variance[0] for m in estimate_msgs])
    assert np.median(position_variance) < NOISE_RAD**2

    # a lossy link: the lost samples are counted in samples_dropped, about as many as are missing
    request = SetParameters.Request(
        parameters=[
            Parameter(
                name="loss_probability", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.05)
            )
        ]
    )
    assert client.call(SetParameters, "/sarathi_sim/simulator/set_parameters", request).results[0].successful
    time.sleep(0.3)
    lossy_from = stamp(raw[-1][1])
    time.sleep(2.0)
    request.parameters[0].value.double_value = 0.0
    assert client.call(SetParameters, "/sarathi_sim/simulator/set_parameters", request).results[0].successful
    time.sleep(0.3)
    lossy_raw = [m for _, m in raw if lossy_from < stamp(m) <= lossy_from + 2.0]
    lossy_estimates = [m for _, m in estimates if lossy_from < stamp(m) <= lossy_from + 2.0]
    intervals = np.diff([stamp(m) for m in lossy_raw])
    missing = int(np.sum(np.maximum(0, np.round(intervals / 0.004) - 1)))
    counted = sum(m.samples_dropped for m in lossy_estimates[1:])
    assert missing > 10, missing  # ~5 % of 500 cycles
    assert abs(counted - missing) <= max(3, 0.2 * missing), (counted, missing)
    gap_variance = [m.position_variance[0] for m in lossy_estimates if m.samples_dropped > 0]
    assert np.median(gap_variance) > np.median(position_variance)  # predicted over a gap: less sure

    # ~/reset: the next estimate starts afresh from the measurement
    before = stamp(estimates[-1][1])
    reset = client.call(Trigger, "/sarathi/estimator/reset", Trigger.Request())
    assert reset.success, reset.message
    time.sleep(0.5)
    restarted = [m for _, m in estimates if stamp(m) > before and m.velocity_variance[0] > 1.0]
    assert restarted, "no estimate started afresh"  # velocity unknown: only just restarted
    measured = {stamp(m): list(m.position) for _, m in raw}
    checked = [m for m in restarted if stamp(m) in measured]  # (unless our recorder missed that one)
    assert checked and all(list(m.position) == measured[stamp(m)] for m in checked)
