# The cell host of a system split across two hosts (docs/two-hosts.md): the real-time PC next to the
# robot. The robot link and the whole control loop run here, so a lost network stops the arm here,
# without the server: the simulator (or the real arm and hand servers), robot, estimator,
# interpolator, motion controller, sequencer, free motion and the event processor (it latches the
# fault and stops the robot). Planning and the user's tools run on the server (config/server.yaml).
#
#   cell$   ./sarathi up --config config/cell.yaml
#   cell$   SARATHI_HOST_CONFIG=config/cell.yaml ./sarathi status     # every component, with its host
name: cell
compose: false
startup_timeout_s: 60          # per component; generous: a loaded PC is slow to start Python
host:
  name: cell
  address: 10.77.0.1          # this host on the network between the hosts
  peers: {server: 10.77.0.2}  # the other host: name -> address
  # domain_id: 0              # the same on both hosts; default: $ROS_DOMAIN_ID, else 0
  discovery_range: SYSTEM_DEFAULT   # unicast discovery to the peers, no multicast, no shared memory
  peer_timeout_s: 60          # start-up: longest wait for the server's manager to answer
  peer_lease_s: 1.0           # the server silent this long: lost, the arm is stopped
processes:
  simulator:
    command: [python, -m, sarathi_sim.node, --ros-args,
              -p, arm_port:=49152, -p, hand_port:=49153, -p, cycle_s:=0.004,
              -p, max_late_cycles:=100,
              -p, "initial_position_rad:=[0.0, -1.5707963267948966, 1.5707963267948966, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"]
components:
  event_processor:
  robot:
    plugin: kuka_kr5_sdh
    parameters:
      host_name: 127.0.0.1     # the arm and hand servers: on the cell, never across the network
      host_port: 49152
      kuka_kr5_sdh.hand_port: 49153
  estimator:
  interpolator:
    after: [event_processor]   # not after the server's trajectory generator: the cell stands alone
  motion_controller:
  sequencer:
  free_motion:
