# The full graph on the simulator: the MuJoCo simulator stands in for the KUKA
# arm server and the Schunk SDH hand server (UDP on 127.0.0.1). Every component
# runs in its own process; `compose: true` would put them in one. Components that
# are not listed do not run.
name: sim
compose: false
startup_timeout_s: 20
processes:
  simulator:
    command: [python, -m, sarathi_sim.node, --ros-args,
              -p, arm_port:=49152, -p, hand_port:=49153, -p, cycle_s:=0.004,
              -p, max_late_cycles:=100,   # 0.4 s: Python on a loaded laptop; a KR C4 allows far fewer
              # the arm starts at KUKA's home (zero is inside the appendix B cylinder), the hand open
              -p, "initial_position_rad:=[0.0, -1.5707963267948966, 1.5707963267948966, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"]
components:
  event_processor:
  reporter:
  robot:
    plugin: kuka_kr5_sdh
    parameters:
      host_name: 127.0.0.1
      host_port: 49152
      kuka_kr5_sdh.hand_port: 49153
  estimator:
  parameter_estimator:
  path_planner:
    plugin: rrt_connect
    parameters:
      scene_file: config/scenes/appendix_b/kuka_scene.iv   # the thesis's scene (appendix B.3.3)
  trajectory_generator:
  interpolator:
  motion_controller:
  sequencer:
  free_motion:
  command_processor:
