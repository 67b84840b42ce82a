"""Every hint of the fault path names a command that works: the robot's process is killed (the arm server
then stops the arm with link_lost), and the commands the hints name — exactly as written — bring the
system back, so that a move succeeds."""

from __future__ import annotations

import os
import re
import shlex
import signal
import time

import pytest

from sarathi_msgs.action import MoveTo
from sarathi_msgs.msg import ErrorCode
from sarathi_msgs.srv import GetStatus
from sarathi_sim.ports import free_udp_ports
from test_faults import component_pid
from test_move_to import home, joint
from test_planning import BEHIND_CYLINDER, SCENE
from test_robot import sim_config

pytestmark = pytest.mark.system

#: a command of the CLI in a hint: './sarathi WORDS' in quotes
COMMAND = re.compile(r"'\./sarathi ([^']+)'")
AWAY = BEHIND_CYLINDER  # rad, planned around the appendix B scene
COMPONENTS = (
    f"  path_planner:\n    parameters: {{scene_file: {SCENE}}}\n  trajectory_generator:\n"
    "  motion_controller:\n  command_processor:\n"
)


def commands_in(hint: str) -> list[str]:
    return COMMAND.findall(hint)


def test_each_hint_after_the_robot_process_is_killed_names_the_command_that_clears_it(system, client):
    arm, hand = free_udp_ports(2)
    up = system(sim_config(arm, hand, components=COMPONENTS, name="fault-hints-test"))
    home(client)
    victim = component_pid(up.process.pid, "robot")
    os.kill(victim, signal.SIGKILL)

    deadline = time.monotonic() + 60.0  # restarted by the lifecycle manager, active again
    status = ""
    while time.monotonic() < deadline:
        status = up.cli("status", "robot").stdout
        if " active " in status and component_pid(up.process.pid, "robot") != victim:
            break
        time.sleep(0.5)
    assert " active " in status, status
    time.sleep(2.0)  # the arm server has given up on the dead process

    hints = {}
    state = client.call(GetStatus, "/sarathi/get_status", GetStatus.Request(max_events=200))
    assert state.fault_active, "killing the robot latched no fault"
    hints["latched fault"] = state.fault.hint
    for event in state.events:
        if event.severity >= event.CRITICAL:
            hints[f"event {event.type}"] = event.error.hint
    refused = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(AWAY)]))[1].result
    assert refused.error_code.val == ErrorCode.FAULT_ACTIVE, refused.error_code.message
    hints["refused goal"] = refused.error_code.hint
    shown = up.cli("status").stdout  # the latched fault is in plain sight, with its hint
    assert "A FAULT IS LATCHED" in shown and state.fault.hint in shown, shown

    named = {where: commands_in(hint) for where, hint in hints.items()}
    assert all(named.values()), f"a hint names no command: {hints}"
    ran = []
    for commands in named.values():
        for command in commands:
            if command in ran:
                continue
            done = up.cli(*shlex.split(command), timeout=60.0)
            assert done.returncode == 0, f"'{command}' failed: {done.stdout}{done.stderr}"
            ran.append(command)
    time.sleep(1.5)  # the cleared fault reaches the command processor
    moved = client.send_goal(MoveTo, "/sarathi/move_to", MoveTo.Goal(key_points=[joint(AWAY)]), timeout=120.0)[1].result
    assert moved.error_code.val == ErrorCode.SUCCESS, (
        f"after {ran}: {moved.error_code.message} ({moved.error_code.hint}); the hints: {hints}"
    )
    assert "restarted robot" in up.stop()
