# The complete scene of thesis appendix B.3.3 (appendix_b/kuka_scene.iv with table.iv),
# in Sarathi's YAML scene format: metres, radians. Loads to the same Scene as the .iv.
version: 1
description: KUKA KR5 sixx R850 on a table with a cube and a cylinder (thesis appendix B.3.3)
robot:
  # the .iv's `translation -100 85 185` (mm) places MPK's kuka.rob origin, 185 mm above
  # the base's underside; Sarathi's URDF has base_link at the underside, on the table
  # top (z = 0): the Inventor loader makes that correction, so both files agree.
  pose: {xyz: [-0.1, 0.085, 0.0]}
  file: kuka.rob
obstacles:
  - id: box
    pose: {xyz: [0.15, 0.15, 0.06]}
    box: [0.12, 0.12, 0.12]
  - id: cyl
    # Inventor: Rotation {1 0 0 -1.57} of a y-axis cylinder. Sarathi's cylinders are along
    # z, so roll = -1.57 - pi/2: the axis is (0, cos 1.57, -sin 1.57), vertical to 0.8 mrad.
    pose: {xyz: [0.15, 0.15, 0.5], rpy: [-3.140796326794897, 0, 0]}
    cylinder: {radius: 0.12, height: 0.2}
  - id: table
    pose: {xyz: [0, 0, -0.005]}
    box: [1.2, 1.2, 0.01]
