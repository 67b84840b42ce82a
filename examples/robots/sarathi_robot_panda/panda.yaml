# The Franka Emika Panda on a table with a box, without hardware: the robot component loads the
# `panda` plugin of this directory's distribution (a MockRobot: set-points become the state), so no
# simulator process is needed. Every component runs in one process (`compose: true`), which starts
# in a few seconds on a laptop. From the checkout's root, with the distribution installed (README.md):
#
#   ./sarathi up --config examples/robots/sarathi_robot_panda/panda.yaml
name: panda
compose: true
startup_timeout_s: 30
components:
  event_processor:
  reporter:
  robot:
    plugin: panda
    parameters:
      # Franka's ready pose (panda_joint1..7, rad), the gripper half open (panda_finger_joint1, m):
      # inside the limits and clear of the table and the box
      panda.initial_position_rad: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398, 0.035]
  estimator:
  path_planner:
    plugin: rrt_connect
    parameters:
      scene_file: examples/robots/sarathi_robot_panda/scene.yaml   # relative to where `up` runs
  trajectory_generator:
  interpolator:
  motion_controller:
  sequencer:
  free_motion:
  command_processor:
