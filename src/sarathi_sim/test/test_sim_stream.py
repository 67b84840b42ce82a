"""Stream mode (absolute set-points every cycle): the profile's clamps and holding, and the arm server."""

from __future__ import annotations

import numpy as np
import pytest

from sarathi_sim.profile import PtpProfile
from sarathi_sim.simulator import Simulator
from sim_testing import UdpClient
from test_sim_servers import TARGET, VELOCITY, exchange, registered

DT = 0.004
VMAX = np.array([2.0, 2.0, 4.0])
AMAX = 2.0 * VMAX
TOLERANCE = 1e-9


def cosine(start: np.ndarray, goal: np.ndarray, duration_s: float, dt: float = DT) -> np.ndarray:
    """Set-points, shape (N + 1, dof), of a move from rest to rest with a cosine speed profile."""
    s = 0.5 * (1.0 - np.cos(np.pi * np.arange(round(duration_s / dt) + 1) * dt / duration_s))
    return start + s[:, None] * (goal - start)


def streamed(profile: PtpProfile, targets, extra_steps: int = 0):
    """Stream one target per step (None: none that step), then hold; returns the set-points (N, dof)."""
    out = []
    for target in targets:
        if target is not None:
            profile.stream(target)
        out.append(profile.step(DT)[0])
    out.extend(profile.step(DT)[0] for _ in range(extra_steps))
    return np.array(out)


def derivatives(setpoints: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(velocities, accelerations) of set-points that begin from rest at `start`."""
    velocity = np.diff(np.vstack([start, setpoints]), axis=0) / DT
    return velocity, np.diff(np.vstack([np.zeros(len(start)), velocity]), axis=0) / DT


def test_a_feasible_stream_is_followed_exactly_and_nothing_is_clamped():
    start = np.array([0.1, -0.2, 0.3])
    profile = PtpProfile(start, [-3.0] * 3, [3.0] * 3, vmax=VMAX, amax=5.0, joint_amax=AMAX)
    targets = cosine(start, start + [0.5, -0.4, 0.0], 1.0)[1:]
    setpoints = streamed(profile, targets, extra_steps=1)
    np.testing.assert_array_equal(setpoints[:-1], targets)  # each step lands on its target
    np.testing.assert_array_equal(setpoints[-1], targets[-1])
    assert profile.clamped_steps == 0 and profile.streaming and not profile.moving


def test_a_jump_is_clamped_to_the_limits_and_ends_at_rest_on_the_target():
    start = np.zeros(3)
    profile = PtpProfile(start, [-3.0] * 3, [3.0] * 3, vmax=VMAX, amax=5.0, joint_amax=AMAX)
    goal = np.array([1.0, -0.05, 0.0])
    setpoints = streamed(profile, [goal], extra_steps=400)
    velocity, acceleration = derivatives(setpoints, start)
    assert np.all(np.abs(velocity) <= VMAX + TOLERANCE)
    assert np.all(np.abs(acceleration) <= AMAX + 1e-6)
    assert profile.clamped_steps > 50
    np.testing.assert_array_equal(setpoints[-1], goal)
    assert not profile.moving
    overshoot = np.max(np.abs(setpoints[:, :2]) - np.abs(goal[:2]))
    assert overshoot <= AMAX[0] * DT * DT  # it braked onto the target, no swinging
    assert abs(velocity[:, 0]).max() == pytest.approx(VMAX[0])  # and the long way was at full speed


def test_when_targets_stop_coming_the_set_point_holds_the_last_one():
    start = np.zeros(3)
    profile = PtpProfile(start, vmax=VMAX, amax=5.0, joint_amax=AMAX)
    trajectory = cosine(start, np.array([0.6, 0.3, -0.2]), 1.0)
    half = trajectory[1 : len(trajectory) // 2]  # the stream breaks off at full speed
    setpoints = streamed(profile, half, extra_steps=300)
    velocity, acceleration = derivatives(setpoints, start)
    assert np.all(np.abs(acceleration) <= AMAX + 1e-6)
    assert np.max(np.abs(setpoints[-1] - half[-1])) < 1e-9 and not profile.moving
    overshoot = np.max(np.abs(setpoints - start), axis=0) - np.abs(half[-1] - start)
    speed = np.abs(half[-1] - half[-2]) / DT
    assert np.all(overshoot <= speed**2 / (2.0 * AMAX) + speed * DT)  # braked at the limit, came back
    assert np.all(overshoot > 0.5 * speed**2 / (2.0 * AMAX))


def test_a_missed_cycle_costs_a_fraction_of_a_step():
    """Jitter: a cycle without a new target, then two targets' worth in the next one."""
    start = np.zeros(3)
    profile = PtpProfile(start, vmax=VMAX, amax=5.0, joint_amax=AMAX)
    trajectory = cosine(start, np.array([0.4, -0.4, 0.2]), 1.0)[1:]  # at most half the acceleration limit
    targets = [None if k % 7 == 3 else target for k, target in enumerate(trajectory)]
    setpoints = streamed(profile, targets, extra_steps=100)
    step = np.max(np.abs(np.diff(trajectory, axis=0)), axis=0)
    error = np.abs(setpoints[: len(trajectory)] - trajectory)
    assert np.all(error.max(axis=0) <= 1.1 * step)  # never more than a step behind (or ahead)
    np.testing.assert_allclose(setpoints[-1], trajectory[-1], atol=1e-9)
    _, acceleration = derivatives(setpoints, start)
    assert np.all(np.abs(acceleration) <= AMAX + 1e-6)


def test_ptp_and_stop_leave_stream_mode_smoothly():
    start = np.zeros(3)
    profile = PtpProfile(start, vmax=VMAX, amax=5.0, joint_amax=AMAX)
    ramp = start + np.outer(np.arange(1, 41) ** 2 * 0.5 * 2.0 * DT * DT, [1.0, 1.0, 0.0])  # 2 rad/s^2
    setpoints = list(streamed(profile, ramp))
    profile.set_target([1.0, 1.0, 0.0], [1.0] * 3, [4.0] * 3)  # continues from the stream's velocity
    assert not profile.streaming
    for _ in range(1000):
        if not profile.moving:
            break
        setpoints.append(profile.step(DT)[0])
    np.testing.assert_array_equal(setpoints[-1], [1.0, 1.0, 0.0])
    velocity, acceleration = derivatives(np.array(setpoints), start)
    assert np.abs(acceleration).max() <= AMAX.max() + 1e-6  # no jump where the stream ended

    profile.stream(setpoints[-1] + [0.0, 0.0, 0.5])  # a jump: joint 3 sets off
    setpoints = list(streamed(profile, [None] * 20))
    assert profile.stop() > 0.0 and not profile.streaming
    while profile.moving:
        setpoints.append(profile.step(DT)[0])
    velocity, acceleration = derivatives(np.array(setpoints), np.array([1.0, 1.0, 0.0]))
    assert np.abs(acceleration).max() <= AMAX[2] + 1e-6 and velocity[-1, 2] == 0.0
    assert setpoints[-1][2] < 0.5  # stopped short of the target


# ------------------------------------------------------------------ arm server
def stream_replies(targets):
    """A reply function for `exchange` that streams `targets[k]` in the k-th reply, then repeats
    the last one (as the robot's link does)."""
    sent = []

    def reply(state):
        sent.append(state.ipoc)
        return dict(cmd="stream", target=tuple(targets[min(len(sent), len(targets)) - 1]))

    return reply


def test_the_arm_server_follows_a_stream_one_cycle_later_in_mode_stream(make_sim, make_client):
    sim: Simulator = make_sim()
    client: UdpClient = registered(sim, make_client)
    start = np.array(exchange(sim, client, 2)[-1].setpoint)
    trajectory = cosine(start, start + [0.5, -0.3, 0.4, 0.0, 0.2, -0.6], 1.0)[1:]
    states = exchange(sim, client, len(trajectory) + 50, stream_replies(trajectory))
    setpoints = np.array([s.setpoint for s in states])
    # the reply to state k moves the set-point in the cycle that sends k+1, reported in state k+2
    np.testing.assert_allclose(setpoints[2 : len(trajectory) + 2], trajectory, rtol=0, atol=1e-9)
    assert {s.mode for s in states[2:]} == {"stream"}
    assert sim.arm.stream_clamped == 0 and sim.arm.stream_held == 0
    assert all(s.late_cycles == 0 and s.error == "" for s in states)
    tracking = max(np.abs(np.subtract(s.position, s.setpoint)).max() for s in states)
    assert tracking < 3e-3 and not states[-1].moving


def test_the_arm_server_clamps_jumps_and_holds_through_lost_replies(make_sim, make_client):
    sim: Simulator = make_sim(max_late_cycles=50)
    client = registered(sim, make_client)
    start = np.array(exchange(sim, client, 2)[-1].setpoint)
    jump = start + [0.3, 0.0, 0.0, 0.0, 0.0, 0.0]
    states = exchange(sim, client, 1, stream_replies([jump]))
    states += exchange(sim, client, 5, reply=False)  # five replies lost: it holds and counts
    assert [s.late_cycles for s in states[1:]] == [0, 1, 2, 3, 4]  # counted at the next cycle
    assert sim.arm.stream_held == 4 and sim.arm.mode == "stream"
    states += exchange(sim, client, 200, lambda s: dict(cmd="stream", target=tuple(jump)))  # repeated
    setpoints = np.array([s.setpoint for s in states])
    a1_speed = np.abs(np.diff(setpoints[:, 0])) / DT
    vmax = sim.physics.velocity_limit[0]
    assert a1_speed.max() <= vmax + 1e-9
    assert np.abs(np.diff(a1_speed)).max() / DT <= 2.0 * vmax * (1 + 1e-4)  # stream_acceleration_ratio 2
    assert sim.arm.stream_clamped > 10
    np.testing.assert_allclose(states[-1].setpoint, jump, atol=1e-12)
    assert states[-1].mode == "stream" and states[-1].error == "" and states[-1].late_cycles == 0


def test_an_older_stream_target_ptp_and_stop_leave_or_keep_stream_mode(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client)
    start = np.array(exchange(sim, client, 2)[-1].setpoint)
    near = start + 0.001
    states = exchange(sim, client, 3, lambda s: dict(cmd="stream", target=tuple(near)))
    newest = states[-1].ipoc
    client.command("stream", newest - 2, target=tuple(start + 0.002))  # reordered: older than the newest
    exchange(sim, client, 20)
    np.testing.assert_allclose(sim.arm.profile.setpoint, near, atol=1e-12)
    exchange(sim, client, 1, lambda s: dict(cmd="ptp", target=TARGET, velocity=VELOCITY))
    states = exchange(sim, client, 40)
    assert states[-1].mode == "ptp" and states[-1].moving
    here = states[-1].setpoint
    states = exchange(sim, client, 1, lambda s: dict(cmd="stream", target=here))
    states += exchange(sim, client, 2)
    assert states[-1].mode == "stream"
    states += exchange(sim, client, 1, lambda s: dict(cmd="stop"))
    states += exchange(sim, client, 300)
    assert states[-1].mode == "stopped" and not states[-1].moving
    speed = np.abs(np.diff(np.array([s.setpoint for s in states]), axis=0)) / DT
    assert np.all(np.abs(np.diff(speed, axis=0)).max(axis=0) / DT <= 2.0 * sim.physics.velocity_limit[:6] * (1 + 1e-4))


def test_a_frozen_joint_still_stops_a_stream_with_joint_frozen(make_sim, make_client):
    sim = make_sim()
    client = registered(sim, make_client)
    start = np.array(exchange(sim, client, 2)[-1].setpoint)
    sim.inject_fault("freeze_joint", "a2", 1.0)
    trajectory = cosine(start, start + [0.0, 0.4, 0.0, 0.0, 0.0, 0.0], 0.5)[1:]
    states = exchange(sim, client, len(trajectory), stream_replies(trajectory))
    failed = [s for s in states if s.error]
    assert failed and failed[0].error == "joint_frozen" and failed[-1].mode == "error"
    held = np.array(failed[-1].setpoint)
    states = exchange(sim, client, 50, lambda s: dict(cmd="stream", target=tuple(trajectory[-1])))
    assert states[-1].mode == "error"  # streams are refused while in error
    assert abs(states[-1].setpoint[1] - held[1]) < 0.1 and states[-1].setpoint[1] < trajectory[-1][1] - 0.1
