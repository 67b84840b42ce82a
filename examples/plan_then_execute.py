"""Plan first, look at the result, then move: a path planned by the path planner alone
(/sarathi/plan_path) and executed by the motion controller (/sarathi/execute_path); then a
motion planned and timed without moving (move_to with plan_only) and executed afterwards.

Run against a system brought up with ``./sarathi up`` (config/sim.yaml), from another terminal:

    ./sarathi exec python examples/plan_then_execute.py
"""

from home import BEHIND_CYLINDER, HOME, go_home

from sarathi_core.client import Sarathi, joint

with Sarathi() as sarathi:
    go_home(sarathi)

    planned = sarathi.plan(joint(BEHIND_CYLINDER))
    print(
        f"{planned.planner}: {len(planned.path)} waypoints, {planned.length:.2f} rad, "
        f"{planned.planning_time * 1000:.1f} ms; the path (rad):"
    )
    for row in planned.path:
        print("  ", row.round(3))
    moved = sarathi.execute(planned, velocity_scaling=0.5)
    print(
        f"executed with {moved.controller} in {moved.execution_time:.2f} s, "
        f"final error {moved.final_error * 1000:.2f} mrad"
    )

    timed = sarathi.move_to(joint(HOME), plan_only=True, velocity_scaling=0.5)
    print(
        f"planned and timed with {timed.trajectory_generator}: {timed.duration:.2f} s, "
        f"{len(timed.trajectory.times)} samples; peak joint speed "
        f"{abs(timed.trajectory.velocities).max():.2f} rad/s"
    )
    moved = sarathi.execute(timed)  # its path and its trajectory, as planned
    print(f"home again in {moved.execution_time:.2f} s")
