"""Change the planning scene while the system runs, and see what it does to free motion and to
planning: a box put on the straight line between two positions makes free motion refuse that line
(PATH_IN_COLLISION, with a hint); move_to plans around it; without the box, free motion goes
straight. Last, a move that does not wait, cancelled on the way.

Run against a system brought up with ``./sarathi up`` (config/sim.yaml), from another terminal:

    ./sarathi exec python examples/scene_and_free_motion.py
"""

import time

from home import HOME, go_home

from sarathi_core.client import CancelledError, CollisionError, Sarathi, box, joint

ASIDE = [1.2, -1.4, 1.6, 0.0, 1.4, 0.0]  # rad; the straight line there is free
MIDWAY = [(a + b) / 2 for a, b in zip(HOME, ASIDE)]

with Sarathi() as sarathi:
    go_home(sarathi)

    in_the_way = sarathi.solve_fk(MIDWAY).xyz  # where the tcp passes half-way, base frame, m
    change = sarathi.set_scene(box("crate", [0.08, 0.08, 0.08], in_the_way), mode="add")
    print(f"scene revision {change.revision}: {', '.join(change.object_ids)}")
    try:
        sarathi.free_motion(ASIDE)
    except CollisionError as error:
        print(f"free motion refused: {error.message}\n  hint: {error.hint}")
    done = sarathi.move_to(joint(ASIDE), velocity_scaling=0.5)
    print(f"move_to went around it: {len(done.path)} waypoints, final error {done.final_error * 1000:.2f} mrad")

    go_home(sarathi)
    sarathi.remove_objects("crate")
    moved = sarathi.free_motion(ASIDE, velocity_scaling=0.5)
    print(f"without the crate, free motion went straight (error {moved.final_error * 1000:.2f} mrad)")

    running = sarathi.move_to(joint(HOME), velocity_scaling=0.2, wait=False)
    while not running.done() and (
        running.feedback is None or running.feedback.stage != "executing" or running.feedback.progress < 0.3
    ):
        time.sleep(0.05)
    running.cancel()
    try:
        running.result()
    except CancelledError as error:
        print(f"cancelled on the way: {error.message}")
    print("the robot stopped at", sarathi.get_position().positions[:6].round(3), "rad")
