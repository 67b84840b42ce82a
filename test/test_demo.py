"""`./sarathi demo` (the README's first command) does its whole job, records it and plots it, and exits 0."""

from __future__ import annotations

import pathlib
import re

import numpy as np
import pytest

from sarathi_system import cli, decode_bag

pytestmark = pytest.mark.system

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MOVE_TO_GOAL = "/sarathi/move_to/_action/send_goal/_service_event"


def test_the_demo_moves_the_robot_through_key_points_around_the_cylinder(env, tmp_path):
    done = cli("demo", env=env, timeout=300.0)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    assert re.search(r"planned by rrt_connect in \d+ ms: (\d+) waypoints", output), output
    assert re.search(r"timed by toppra: [\d.]+ s", output), output
    final = re.search(r"executed by time_invariant in [\d.]+ s; final joint error ([\d.]+) mrad", output)
    assert final and float(final.group(1)) <= 5.0, output
    assert "FAILED" not in output, output

    # ---- the bag, in a run folder under $SARATHI_STATE_DIR/runs, readable by rosbags on its own
    recorded = re.search(r"^  recorded to (.+)$", output, re.MULTILINE)
    assert recorded, output
    bag = pathlib.Path(recorded.group(1))
    runs = tmp_path / "state" / "runs"
    assert bag.parent.parent == runs and bag.parent.name.startswith("demo-"), bag
    decoded = decode_bag(bag)  # every message, by rosbags' AnyReader on its own
    assert {"/joint_states", MOVE_TO_GOAL} <= set(decoded), sorted(decoded)
    states, goals = decoded["/joint_states"], decoded[MOVE_TO_GOAL]
    positions = np.array([s.position[:6] for s in states])
    stamps = np.array([s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in states])
    assert len(states) > 500 and all(len(s.position) >= 6 for s in states)
    assert np.all(np.isfinite(positions))
    assert np.all(np.diff(stamps) > 0) and stamps[-1] - stamps[0] > 3.0, (stamps[0], stamps[-1])
    assert np.ptp(positions, axis=0).max() > 0.5, "the bag does not hold the motion"
    assert len(goals) == 1 and len(goals[0].request[0].goal.key_points) == 3

    # ---- the plots, in the same folder
    plots = re.search(r"^  plots in (.+)$", output, re.MULTILINE)
    assert plots and pathlib.Path(plots.group(1)) == bag.parent, output
    names = re.findall(r"^    (\S+\.png): ", output, re.MULTILINE)
    assert {"execution.png", "trajectory_toppra.png"} <= set(names), output
    for name in names:
        data = (bag.parent / name).read_bytes()
        assert len(data) > 10_000 and data[:8] == PNG_SIGNATURE, name
