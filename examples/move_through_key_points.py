"""Move the KR5 through key points in one call: a tcp pose on the way, then a joint position behind
the appendix B cylinder, then home. Sarathi plans a collision-free path through them, times it and
moves the robot along it (/sarathi/move_to), printing each stage as it goes.

Run against a system brought up with ``./sarathi up`` (config/sim.yaml), from another terminal:

    ./sarathi exec python examples/move_through_key_points.py
"""

from home import BEHIND_CYLINDER, HOME, go_home

from sarathi_core.client import Sarathi, joint, pose

ON_THE_WAY = [0.6, -1.3, 1.6, 0.0, 0.9, 0.0]  # rad; we pass its tcp pose
stages = []


def show(feedback) -> None:
    """Print each stage of the motion as it starts (called from the client's thread)."""
    if not stages or stages[-1] != feedback.stage:
        stages.append(feedback.stage)
        print(f"  {feedback.stage} ...")


with Sarathi() as sarathi:
    go_home(sarathi)
    tcp = sarathi.solve_fk(ON_THE_WAY)  # the tcp pose of those joint values, base frame
    print(f"moving through the tcp pose at {tcp.xyz.round(3)} m to behind the cylinder:")
    done = sarathi.move_to(pose(tcp.xyz, tcp.quat_xyzw), joint(BEHIND_CYLINDER), velocity_scaling=0.5, on_feedback=show)
    print(
        f"planned with {done.planner} in {done.planning_time * 1000:.1f} ms ({len(done.path)} waypoints), "
        f"trajectory {done.duration:.2f} s, moved in {done.execution_time:.2f} s, "
        f"final error {done.final_error * 1000:.2f} mrad"
    )
    done = sarathi.move_to(joint(HOME), velocity_scaling=0.5)
    print(f"back home in {done.execution_time:.2f} s")
