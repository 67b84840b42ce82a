# A shelf in front of the robot (robot base at the origin, looking along +x):
# 0.8 m wide, 0.3 m deep, front edge 0.55 m from the base axis, boards at 0.3, 0.6
# and 0.9 m (top). Metres, radians.
version: 1
description: open shelf with three boards in front of the robot
robot:
  pose: {xyz: [0, 0, 0]}
obstacles:
  - id: shelf
    pose: {xyz: [0.7, 0, 0]}           # the shelf's frame: centre of its footprint, on the floor
    parts:
      - {pose: {xyz: [0, 0.41, 0.46]}, box: [0.3, 0.02, 0.92]}     # left side
      - {pose: {xyz: [0, -0.41, 0.46]}, box: [0.3, 0.02, 0.92]}    # right side
      - {pose: {xyz: [0.16, 0, 0.46]}, box: [0.02, 0.84, 0.92]}    # back
      - {pose: {xyz: [0, 0, 0.3]}, box: [0.3, 0.8, 0.02]}          # board 1
      - {pose: {xyz: [0, 0, 0.6]}, box: [0.3, 0.8, 0.02]}          # board 2
      - {pose: {xyz: [0, 0, 0.91]}, box: [0.3, 0.84, 0.02]}        # top board
