# The Panda's workbench: a table and a box on it, in front of the arm, between the two sides it
# reaches. Sarathi's YAML scene format (sarathi_planner/scene/yaml_format.py); metres, radians.
# The robot's base (panda_link0) is the world origin. The collision model of example-robot-data's
# panda_collision.urdf wraps the base in spheres that reach 0.09 m below it, so the table top lies
# 0.1 m below the base, as if the arm stood on a 10 cm mount.
version: 1
description: a table and a box in front of the Panda
robot:
  pose: {xyz: [0, 0, 0]}
obstacles:
  - id: table
    pose: {xyz: [0.3, 0, -0.12]}       # top at z = -0.1
    box: [1.2, 1.4, 0.04]
  - id: box
    pose: {xyz: [0.55, 0, 0.15]}       # standing on the table, up to z = 0.4
    box: [0.15, 0.15, 0.5]
