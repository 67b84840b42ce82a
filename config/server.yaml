# The server host of a system split across two hosts (docs/two-hosts.md): planning and the user's
# tools. Path planner, trajectory generator, command processor (the clients' /sarathi/move_to),
# reporter and parameter estimator. Nothing here commands the robot directly: the motion runs on
# the cell (config/cell.yaml), which stops the arm by itself when this host falls silent.
#
#   server$ ./sarathi up --config config/server.yaml
#   server$ export SARATHI_HOST_CONFIG=config/server.yaml    # then every ./sarathi command meets the cell
#   server$ ./sarathi move --joint -0.173,0.392,-0.284,0.041,-1.492,0.0
name: server
compose: false
startup_timeout_s: 60          # its components wait for the cell's robot to be active
host:
  name: server
  address: 10.77.0.2
  peers: {cell: 10.77.0.1}
  # domain_id: 0
  discovery_range: SYSTEM_DEFAULT
  peer_timeout_s: 60
  peer_lease_s: 1.0            # the cell silent this long: its components reported lost, the goal aborted
components:
  reporter:
  parameter_estimator:
  path_planner:
    plugin: rrt_connect
    parameters:
      scene_file: config/scenes/appendix_b/kuka_scene.iv   # the thesis's scene (appendix B.3.3)
  trajectory_generator:
  command_processor:
