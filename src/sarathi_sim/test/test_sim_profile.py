"""PtpProfile: synchronised trapezoids that end at rest, smooth re-planning, stop, RSI corrections."""

from __future__ import annotations

import numpy as np
import pytest

from sarathi_sim.profile import PtpProfile

DT = 0.004
TOLERANCE = 1e-9


def run(profile: PtpProfile, max_steps: int = 100_000, events: dict | None = None):
    """Step until at rest; returns (set-points (N+1, dof), velocities (N+1, dof)) including the start."""
    positions, velocities = [profile.setpoint], [profile.velocity]
    for k in range(max_steps):
        if events and k in events:
            events[k](profile)
        elif not profile.moving:
            break
        position, velocity = profile.step(DT)
        positions.append(position)
        velocities.append(velocity)
    return np.array(positions), np.array(velocities)


def test_ends_exactly_at_the_target_at_rest():
    profile = PtpProfile(np.zeros(6), vmax=3.0)
    target = np.array([1.0, -0.5, 0.25, 0.0, 2.0, -1.5])
    duration = profile.set_target(target, [1.0] * 6, [2.0] * 6)
    positions, velocities = run(profile)
    np.testing.assert_array_equal(positions[-1], target)
    np.testing.assert_array_equal(velocities[-1], np.zeros(6))
    assert not profile.moving
    assert len(positions) - 1 == pytest.approx(duration / DT, abs=1.0)


def test_velocity_and_acceleration_stay_within_the_limits():
    rng = np.random.default_rng(7)
    for _ in range(50):
        vmax, amax = rng.uniform(0.2, 3.0, 6), rng.uniform(0.5, 10.0, 6)
        profile = PtpProfile(rng.uniform(-1, 1, 6), vmax=3.0)
        profile.set_target(rng.uniform(-2, 2, 6), vmax, amax)
        positions, velocities = run(profile)
        assert np.all(np.abs(velocities) <= vmax + TOLERANCE)
        assert np.all(np.abs(np.diff(velocities, axis=0)) / DT <= amax + 1e-6)


def test_joints_finish_together_on_a_straight_line():
    profile = PtpProfile(np.zeros(4), vmax=5.0)
    target = np.array([2.0, -0.5, 0.1, 0.0])
    profile.set_target(target, [1.0, 1.0, 1.0, 1.0], [4.0, 4.0, 4.0, 4.0])
    positions, _ = run(profile)
    fraction = positions[:, :3] / target[:3]  # the share of its distance each joint has done
    assert np.ptp(fraction, axis=1).max() < 1e-12  # the same at every step: straight line, same finish
    np.testing.assert_array_equal(positions[:, 3], 0.0)


def test_trapezoid_has_acceleration_cruise_and_deceleration_phases():
    profile = PtpProfile([0.0], vmax=5.0)
    profile.set_target([2.0], [1.0], [4.0])  # 0.25 s ramps, 1.75 s cruise
    _, velocities = run(profile)
    speed = velocities[:, 0]
    acceleration = np.diff(speed) / DT
    accelerating = np.flatnonzero(acceleration > 1.0)
    cruising = np.flatnonzero(np.isclose(speed, 1.0))
    decelerating = np.flatnonzero(acceleration < -1.0)
    assert accelerating.size and cruising.size and decelerating.size
    # acceleration[i] lies between speed[i] and speed[i + 1]
    assert accelerating.max() + 1 <= cruising.min() and cruising.max() <= decelerating.min()
    assert speed.max() == pytest.approx(1.0)
    assert 0.25 / DT - 2 <= accelerating.size <= 0.25 / DT + 1
    assert acceleration[accelerating].max() <= 4.0 + 1e-6


def test_short_move_is_a_triangle_below_vmax():
    profile = PtpProfile([0.0], vmax=5.0)
    duration = profile.set_target([0.1], [1.0], [4.0])  # would need 0.5 rad to reach 1 rad/s
    _, velocities = run(profile)
    assert velocities.max() < 1.0
    assert duration == pytest.approx(2.0 * np.sqrt(0.1 / 4.0))
    assert not np.any(np.isclose(velocities[1:-1, 0], velocities[2:, 0]))  # no cruise


def test_retarget_mid_motion_is_continuous_and_within_limits():
    rng = np.random.default_rng(11)
    for trial in range(40):
        vmax, amax = rng.uniform(0.3, 2.0, 6), rng.uniform(1.0, 8.0, 6)
        profile = PtpProfile(np.zeros(6), vmax=3.0)
        profile.set_target(rng.uniform(-2, 2, 6), vmax, amax)
        second = rng.uniform(-2, 2, 6)
        at = int(rng.integers(5, 150))
        positions, velocities = run(
            profile, events={at: lambda p, second=second, vmax=vmax, amax=amax: p.set_target(second, vmax, amax)}
        )
        np.testing.assert_array_equal(positions[-1], np.clip(second, -np.inf, np.inf))
        assert np.all(np.abs(velocities) <= vmax + TOLERANCE), trial
        assert np.all(np.abs(np.diff(velocities, axis=0)) / DT <= amax + 1e-6), trial  # no velocity jump
        assert np.all(np.abs(np.diff(positions, axis=0)) <= vmax * DT + TOLERANCE), trial  # no position jump


def test_retarget_reverses_a_joint_smoothly():
    profile = PtpProfile([0.0], vmax=5.0)
    profile.set_target([2.0], [1.0], [2.0])
    positions, velocities = run(profile, events={100: lambda p: p.set_target([-1.0], [1.0], [2.0])})
    assert velocities.max() > 0.5 and velocities.min() < -0.5
    assert np.all(np.abs(np.diff(velocities[:, 0])) / DT <= 2.0 + 1e-6)
    assert positions[-1, 0] == -1.0


def test_stop_decelerates_at_amax_on_the_path_to_rest():
    profile = PtpProfile(np.zeros(2), vmax=5.0)
    profile.set_target([4.0, 2.0], [1.0, 1.0], [2.0, 2.0])
    positions, velocities = run(profile, events={200: lambda p: p.stop()})
    assert not profile.moving
    assert velocities[-1].tolist() == [0.0, 0.0]
    assert np.all(np.abs(np.diff(velocities, axis=0)) / DT <= 2.0 + 1e-6)
    assert positions[-1, 0] < 4.0  # stopped short of the target
    np.testing.assert_allclose(positions[:, 1], positions[:, 0] / 2.0, atol=1e-12)  # still on the line


def test_position_limits_clamp_target_and_setpoints():
    profile = PtpProfile([0.0, 0.0], lower=[-1.0, -1.0], upper=[1.0, 0.5], vmax=5.0)
    profile.set_target([3.0, 3.0], [1.0, 1.0])
    positions, _ = run(profile)
    assert positions[-1].tolist() == [1.0, 0.5]
    assert positions.max(axis=0).tolist() == [1.0, 0.5]
    profile.add_correction([10.0, 10.0])
    position, _ = profile.step(DT)
    assert position.tolist() == [1.0, 0.5]


def test_rsi_correction_is_clamped_to_vmax_per_cycle():
    profile = PtpProfile(np.zeros(2), vmax=[1.0, 2.0])
    profile.add_correction([0.001, -0.5])
    position, velocity = profile.step(DT)
    assert position == pytest.approx([0.001, -2.0 * DT])
    assert velocity == pytest.approx([0.001 / DT, -2.0])
    position, _ = profile.step(DT)  # a correction applies once
    assert position == pytest.approx([0.001, -2.0 * DT])


def test_commanded_velocity_is_capped_by_the_joint_limit():
    profile = PtpProfile([0.0], vmax=0.5)
    profile.set_target([1.0], [10.0], [100.0])
    _, velocities = run(profile)
    assert velocities.max() == pytest.approx(0.5)


def test_bad_vectors_are_refused():
    profile = PtpProfile(np.zeros(3))
    with pytest.raises(ValueError, match="3 values"):
        profile.set_target([1.0, 2.0], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="> 0"):
        profile.set_target([1.0, 2.0, 3.0], [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        profile.set_target([1.0, float("nan"), 3.0], [1.0, 1.0, 1.0])
