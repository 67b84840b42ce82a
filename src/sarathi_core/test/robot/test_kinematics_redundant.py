"""Kinematics of an arm with more than six joints: the Franka Panda of example-robot-data (7 + a finger)."""

from __future__ import annotations

import pathlib
import sys

import numpy as np

from sarathi_core.robot.kinematics import Kinematics

PANDA = next(
    pathlib.Path(sys.prefix).glob(
        "lib/python3*/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"
    )
)
ARM = tuple(f"panda_joint{i}" for i in range(1, 8))


def test_ik_solves_for_a_seven_joint_arm():
    # the damping of the 6 x 6 task-space system was once sized by the number of active joints
    kinematics = Kinematics(PANDA.read_text(), active_joints=ARM)
    seed = np.array([0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398, 0.035])  # Franka's ready pose
    goal = np.array([-0.9, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785, 0.035])
    target = kinematics.fk(goal, "panda_hand_tcp")
    found = kinematics.ik(target, "panda_hand_tcp", seed)
    assert found.position_error_m <= 1e-4 and found.orientation_error_rad <= 1e-3
    assert np.allclose(kinematics.fk(found.q, "panda_hand_tcp"), target, atol=1e-4)
    assert found.q[7] == seed[7]  # the finger is not an active joint
