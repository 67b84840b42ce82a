"""What the examples share: KUKA's home position and a way to get there from wherever the robot is."""

from sarathi_core.client import CollisionError, ErrorCode, Sarathi, joint

HOME = [0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0]  # rad
BEHIND_CYLINDER = [-0.173, 0.392, -0.284, 0.041, -1.492, 0.0]  # rad, behind the appendix B cylinder


def go_home(sarathi: Sarathi) -> None:
    """Home on a collision-free path. The simulator starts at zero, inside the appendix B cylinder,
    where nothing can be planned: from there only, straight home without a collision check."""
    try:
        sarathi.move_to(joint(HOME), velocity_scaling=0.5)
    except CollisionError as error:
        if error.code != ErrorCode.START_STATE_IN_COLLISION:
            raise
        sarathi.free_motion(HOME, velocity_scaling=0.5, skip_collision_check=True)
