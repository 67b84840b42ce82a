"""STREAM commands on the simulator: a set-point every 4 ms is followed; a jump is refused and stops the robot."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from sarathi_msgs.msg import ErrorCode, JointCommand
from sarathi_msgs.srv import GetPosition
from sarathi_sim.ports import free_udp_ports
from test_robot import recent_events, sim_config

pytestmark = pytest.mark.system

CYCLE_S = 0.004
SENSOR = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)


def cosine_move(start: np.ndarray, delta: np.ndarray, duration_s: float) -> np.ndarray:
    """Set-points every CYCLE_S, shape (N, 6): from rest at `start` to rest at `start + delta`."""
    t = np.arange(1, round(duration_s / CYCLE_S) + 1) * CYCLE_S
    return start + 0.5 * (1.0 - np.cos(np.pi * t / duration_s))[:, None] * delta


def stream(client, setpoints: np.ndarray, velocities: np.ndarray | None = None, first_sequence: int = 1) -> np.ndarray:
    """Publish one STREAM command per cycle from a thread, as a controller would, with feed-forward
    `velocities` (default: the set-points' central differences); returns the time (ROS clock, s)
    each went out, shape (N,)."""
    if velocities is None:
        velocities = np.gradient(setpoints, CYCLE_S, axis=0)
    publisher = client.node.create_publisher(JointCommand, "/sarathi/robot/command", 100)
    deadline = time.monotonic() + 20.0  # the robot's subscription matched ours (on a
    while publisher.get_subscription_count() < 1 and time.monotonic() < deadline:  # loaded machine: s)
        time.sleep(0.02)
    assert publisher.get_subscription_count() >= 1, "the robot does not subscribe to /sarathi/robot/command"
    time.sleep(0.3)  # and its side of the match
    sent = np.zeros(len(setpoints))

    def run() -> None:
        due = time.monotonic()
        for k, q in enumerate(setpoints):
            # one set-point per cycle; after a stall of this thread, go on from where it stopped
            # (a burst to catch up would only be dropped on the way)
            due = max(due + CYCLE_S, time.monotonic()) if k else due
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            command = JointCommand(
                mode=JointCommand.STREAM,
                positions=q.tolist(),
                velocities=velocities[k].tolist(),
                sequence=first_sequence + k,
            )
            stamp = client.node.get_clock().now()
            command.header.stamp = stamp.to_msg()
            sent[k] = stamp.nanoseconds * 1e-9
            publisher.publish(command)

    thread = threading.Thread(target=run, name="stream", daemon=True)
    thread.start()
    thread.join(timeout=len(setpoints) * CYCLE_S + 10.0)
    assert not thread.is_alive()
    return sent


def describe_worst(samples, errors, best, sent, setpoints, start) -> str:
    """Where the ground truth is furthest from the stream: when, which joint, against what."""
    k = int(np.argmax(errors))
    t, q = samples[k]
    commanded = np.array([np.interp(t - best[k], sent, setpoints[:, j]) for j in range(6)])
    j = int(np.argmax(np.abs(commanded - q)))
    return (
        f"ground truth {errors[k] * 1e3:.2f} mrad from the stream, {t - sent[0]:.3f} s into it "
        f"(sample {k} of {len(samples)}): a{j + 1} true {q[j]:.4f}, set-point {best[k] * 1e3:.0f} ms "
        f"before {commanded[j]:.4f}, start {start[j]:.4f}; median error {np.median(errors) * 1e3:.2f} mrad"
    )


def arm_position(client) -> np.ndarray:
    response = client.call(GetPosition, "/sarathi/get_position", GetPosition.Request())
    return np.array(response.joint_state.position[:6])


def test_a_streamed_trajectory_is_followed_and_a_jump_is_refused_and_stops_the_robot(system, client):
    arm, hand = free_udp_ports(2)
    system(sim_config(arm, hand, name="stream-test"))
    truth = client.record(JointState, "/sarathi_sim/ground_truth", SENSOR)
    deadline = time.monotonic() + 10.0
    while not truth and time.monotonic() < deadline:  # discovered: the samples flow before we stream
        time.sleep(0.05)
    assert truth, "no ground truth from the simulator"
    start = arm_position(client)

    # a 2 s cosine move of a1 and a3, from rest to rest, one set-point every 4 ms
    delta = np.array([0.4, 0.0, -0.3, 0.0, 0.0, 0.0])
    setpoints = cosine_move(start, delta, 2.0)
    sent = stream(client, setpoints)
    time.sleep(0.5)
    assert not (rejected := recent_events(client, "command_rejected")), rejected[0].error.message
    assert np.max(np.abs(arm_position(client) - setpoints[-1])) < 0.002

    # Ground truth (stamped by the simulator) against the set-points as they were published: each
    # sample near the commanded path, close to the set-point published d earlier. d is typically a
    # few cycles; where a cycle brings no new target the server holds the last one, braking within
    # the acceleration limit past it, so d may be a few cycles negative. On a loaded machine the way
    # through DDS, the robot node, the UDP exchange or the simulator's process stalls now and then
    # (seen in a 16-minute suite: 0.2-0.3 s): the robot brakes past its last set-point, each joint
    # at its own limit, off the path by up to 12 mrad (a 0.4 s stall, made with SIGSTOP), and then
    # catches up. So the typical sample is on the path and close behind, every sample near it, and
    # few far behind.
    stamped = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m) for _, m in truth]
    samples = [(t, np.array(m.position[:6])) for t, m in stamped if sent[0] + 0.1 <= t <= sent[-1]]
    assert len(samples) > 100, f"{len(samples)} ground-truth samples during the move"
    delays = np.arange(-5, 151) * CYCLE_S
    errors, best = [], []
    for t, q in samples:
        commanded = np.stack([np.interp(t - delays, sent, setpoints[:, j]) for j in range(6)], axis=1)
        error = np.max(np.abs(commanded - q), axis=1)
        errors.append(error.min())
        best.append(delays[error.argmin()])
    assert np.max(errors) < 0.02, describe_worst(samples, errors, best, sent, setpoints, start)
    assert np.median(errors) < 0.001, describe_worst(samples, errors, best, sent, setpoints, start)
    assert np.percentile(errors, 90) < 0.003, f"ground truth {np.percentile(errors, 90) * 1e3:.2f} mrad (p90)"
    assert 0.0 <= np.median(best) <= 8 * CYCLE_S, f"typical delay {np.median(best) * 1e3:.0f} ms"
    late = float(np.mean(np.array(best) > 25 * CYCLE_S))
    assert late < 0.3, f"{late:.0%} of the samples more than 100 ms behind the stream"
    moved = np.array([q for _, q in samples])
    assert np.ptp(moved[:, 0]) > 0.3 and np.ptp(moved[:, 2]) > 0.2  # it really moved

    # a new stream (sequence restarts) that jumps 0.7 rad on a1 after 0.2 s: refused, the robot stops
    # (more than 1.5 x vmax allows a1 over the longest stall a stream may have, stream_gap_s 0.1 s)
    here = arm_position(client)
    back = cosine_move(here, -delta, 1.0)
    jumped = back.copy()
    jumped[50:, 0] += 0.7  # the positions jump, the feed-forward does not
    stream(client, jumped[:150], np.gradient(back, CYCLE_S, axis=0)[:150], first_sequence=1)
    deadline = time.monotonic() + 5.0
    while not (rejected := recent_events(client, "command_rejected")) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert rejected, "no command_rejected event"
    first = rejected[0]
    assert first.error.val == ErrorCode.JOINT_LIMITS_VIOLATED and "step of a1" in first.error.message, (
        first.error.message
    )
    assert all(e.error.val == ErrorCode.JOINT_LIMITS_VIOLATED for e in rejected)  # the rest: dropped
    time.sleep(0.5)
    stopped = arm_position(client)
    time.sleep(0.3)
    assert np.max(np.abs(arm_position(client) - stopped)) < 0.001, "the robot did not come to rest"
    before_jump = back[49]
    assert np.max(np.abs(stopped - before_jump)) < 0.02, (stopped, before_jump)  # stopped at the jump
    assert np.max(np.abs(stopped - back[149])) > 0.02  # not where the stream went
