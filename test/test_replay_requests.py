"""Replaying a recording's requests re-issues only those made from outside the framework: a recorded
``move_to`` again, not the command processor's own ``plan_path`` and ``execute_path`` goals beside it
(which collided with the new ``move_to``'s own: BUSY)."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from sarathi_core.reporter import request_log
from sarathi_core.reporter.recording import Bag
from sarathi_sim.ports import free_udp_ports
from sarathi_system import decode_bag
from test_fault_hints import AWAY, COMPONENTS
from test_move_to import home
from test_robot import sim_config

pytestmark = pytest.mark.system

HOME = "0,-1.5708,1.5708,0,1.5708,0"


def test_replay_requests_reissues_the_recorded_moves_and_not_the_frameworks_own_goals(system, client, tmp_path, env):
    up = system(sim_config(*free_udp_ports(2), components=COMPONENTS, name="replay-requests-test"))
    home(client)
    bag = tmp_path / "moves"
    recorder = subprocess.Popen(
        [sys.executable, "-m", "sarathi_core.cli", "record", "--out", str(bag), "--duration", "40"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    try:
        time.sleep(6.0)  # it has found the request topics
        for target in (",".join(str(v) for v in AWAY), HOME):
            moved = up.cli("move", "--joint", target, "--scaling", "0.8", timeout=90.0)
            assert moved.returncode == 0, moved.stdout + moved.stderr
        recorder.send_signal(2)
        out, _ = recorder.communicate(timeout=30)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.communicate()
    assert "recorded" in out, out

    with Bag(bag) as recorded:  # the bag tells whose requests they were
        topics = recorded.topics
        events = [
            (t, topics[t].type_name, m)
            for t, messages in decode_bag(bag).items()
            if request_log.request_topic(t, topics[t].type_name)
            for m in messages
        ]
        requests = request_log.collect(
            events, since_ns=recorded.started_ns, framework_clients=recorded.framework_clients
        )
    goals = [(r.interface, r.internal) for r in requests if r.kind == request_log.RequestKind.GOAL]
    assert goals.count(("/sarathi/move_to", False)) == 2, goals
    assert goals.count(("/sarathi/plan_path", True)) == 2 and goals.count(("/sarathi/execute_path", True)) == 2
    assert all(internal for interface, internal in goals if interface != "/sarathi/move_to"), goals

    done = up.cli("replay", str(bag), "--requests", timeout=180.0)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "leaving out the framework's own" in done.stdout, done.stdout
    assert "goal /sarathi/plan_path" not in done.stdout and "goal /sarathi/execute_path" not in done.stdout
    results = [line for line in done.stdout.splitlines() if "result of goal" in line]
    assert len(results) == 2 and all("SUCCEEDED" in line for line in results), done.stdout
    assert "BUSY" not in done.stdout, done.stdout
