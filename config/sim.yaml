# The full graph on the simulator configuration. Every component runs in its own
# process; `compose: true` would put them in one. Components not listed do not run.
name: sim
compose: false
startup_timeout_s: 20
components:
  event_processor:
  reporter:
  robot:
    plugin: pending        # kuka_kr5_sdh once the robot issue lands
    parameters:
      host_name: 127.0.0.1
      host_port: 49152
  estimator:
  parameter_estimator:
  path_planner:
  trajectory_generator:
  interpolator:
  motion_controller:
  sequencer:
  free_motion:
  command_processor:
