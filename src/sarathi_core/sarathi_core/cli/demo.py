"""``sarathi demo``: the main job on the simulator, end to end through the public interface.

Brings up config/sim.yaml (simulator + every component), shows every component's
state and plugin, then moves the KR5 through KUKA's home position and two more
joint targets and one Cartesian target with ``/sarathi/goto_position`` and reports
how closely it arrived. Exits 0 only if everything came up and every move arrived.
"""

from __future__ import annotations

import math
import threading
import time

from sarathi_core.framework.errors import ErrorCode, SarathiError

HOME = [0.0, -math.pi / 2, math.pi / 2, 0.0, math.pi / 2, 0.0]
TARGETS = [("home", HOME), ("left", [0.6, -1.3, 1.7, 0.4, 0.9, -0.5]), ("right", [-0.6, -1.7, 2.0, -0.4, 1.1, 0.7])]


def _goto(node, goal, timeout_s: float = 60.0):
    from rclpy.action import ActionClient
    from sarathi_msgs.action import GotoPosition

    client = ActionClient(node, GotoPosition, "/sarathi/goto_position")
    if not client.wait_for_server(timeout_sec=10.0):
        raise SarathiError("the robot's goto_position action is not available", code=ErrorCode.NOT_READY,
                           hint="is the robot component active? see './sarathi status robot'")
    done, holder = threading.Event(), {}

    def accepted(future):
        future.result().get_result_async().add_done_callback(lambda f: (holder.update(r=f.result()), done.set()))

    client.send_goal_async(goal).add_done_callback(accepted)
    if not done.wait(timeout_s):
        raise SarathiError(f"goto_position gave no result within {timeout_s:.0f} s", code=ErrorCode.TIMEOUT)
    client.destroy()
    return holder["r"].result


def move_robot(graph) -> bool:
    """Drive the robot through the demo's targets; print one line per move."""
    from sarathi_msgs.action import GotoPosition
    from sarathi_msgs.msg import KeyPoint
    from sarathi_msgs.srv import SolveFK
    from sensor_msgs.msg import JointState

    from std_srvs.srv import Trigger

    ok = True
    status = graph.status("/sarathi/robot")
    if status.last_error.val == ErrorCode.COMMUNICATION_LOST:
        print(f"\nthe robot reports: {status.last_error.message}; resetting it (/sarathi/robot/reset)")
        reset = graph.call(Trigger, "/sarathi/robot/reset", Trigger.Request())
        print(f"  {reset.message}")
    print("\nmoving the KR5 on the simulator (/sarathi/goto_position):")
    moves = []
    for name, target in TARGETS:
        goal = GotoPosition.Goal(velocity_scaling=0.5, timeout=60.0)
        goal.target.type, goal.target.positions = KeyPoint.JOINT, target
        moves.append((f"joint target '{name}'", goal))
    fk = graph.call(SolveFK, "/sarathi/solve_fk",
                    SolveFK.Request(joint_state=JointState(position=[0.3, -1.4, 1.5, 0.2, 1.2, 0.1])))
    if fk.error_code.val == ErrorCode.SUCCESS:
        goal = GotoPosition.Goal(velocity_scaling=0.5, timeout=60.0)
        goal.target.type, goal.target.pose = KeyPoint.CARTESIAN, fk.poses[0]
        p = fk.poses[0].pose.position
        moves.append((f"tcp pose ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) m", goal))
    for label, goal in moves:
        began = time.monotonic()
        result = _goto(graph.node, goal)
        seconds = time.monotonic() - began
        if result.error_code.val == ErrorCode.SUCCESS:
            print(f"  {label:<34} arrived in {seconds:5.2f} s, largest joint error "
                  f"{result.final_position_error * 1000:5.2f} mrad")
        else:
            ok = False
            print(f"  {label:<34} FAILED: {result.error_code.message} (hint: {result.error_code.hint})")
    return ok
