"""ROS 2 node ``/sarathi_sim/simulator``: the simulated lab robot, a thin shell around `Simulator`.

Not a lifecycle component: it stands in for the KUKA arm server and the Schunk
hand server, which the robot component reaches over UDP (127.0.0.1,
``arm_port`` / ``hand_port``). The simulation runs on a real-time thread
(`RealtimeLoop`, SCHED_FIFO where allowed); ROS only observes and perturbs it:

- ``/sarathi_sim/ground_truth`` (sensor_msgs/JointState): true positions,
  velocities and torques of every actuated joint, at ``publish_rate_hz``;
- ``/sarathi_sim/inject_fault`` (sarathi_msgs/srv/InjectFault);
- ``~/get_timing`` (std_srvs/Trigger): the achieved cycle timing as a JSON object
  in the message; the same figures are logged every ``timing_log_period_s``.

    python -m sarathi_sim.node --ros-args -p urdf:=/path/robot.urdf -p arm_port:=49152
"""

from __future__ import annotations

import gc
import json
import sys
import time

import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from sarathi_core.component import descriptor_for
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_msgs.srv import InjectFault
from sarathi_sim.realtime import RealtimeLoop, set_realtime_priority
from sarathi_sim.simulator import FaultError, Simulator, SimulatorOptions, default_urdf

NAMESPACE = "/sarathi_sim"
LOOP_PRIORITY = 50  # SCHED_FIFO priority of the real-time thread
EXECUTOR_PRIORITY = 49  # and of the ROS executor thread when the loop got SCHED_FIFO (see main)

#: Changeable while running: they go straight to the simulator.
LIVE = ("encoder_noise_rad", "delay_s", "delay_jitter_s", "loss_probability", "max_late_cycles")

PARAMETERS = (
    ParameterSpec(
        "urdf",
        str(default_urdf()),
        "Robot description (URDF file); default (or empty): the KR5 "
        "sixx R850 + SDH of sarathi_robot_kuka. The arm server drives every joint but the SDH's.",
        read_only=True,
    ),
    ParameterSpec("arm_port", 49152, "UDP port of the arm server on 127.0.0.1.", 1024, 65535, read_only=True),
    ParameterSpec(
        "hand_port",
        49153,
        "UDP port of the hand server on 127.0.0.1 (used when the URDF has the SDH joints).",
        1024,
        65535,
        read_only=True,
    ),
    ParameterSpec(
        "cycle_s",
        0.004,
        "Interpolation cycle, s: 0.004 as a KR C4, 0.012 as a KR C2; a multiple of the 1 ms physics step.",
        0.001,
        0.012,
        read_only=True,
    ),
    ParameterSpec(
        "encoder_noise_rad",
        0.0,
        "Standard deviation of the Gaussian encoder noise on measured positions, rad.",
        0.0,
        0.01,
    ),
    ParameterSpec("delay_s", 0.0, "Delay of every datagram the servers receive, s.", 0.0, 1.0),
    ParameterSpec("delay_jitter_s", 0.0, "Extra delay, uniform in [0, delay_jitter_s], s.", 0.0, 1.0),
    ParameterSpec("loss_probability", 0.0, "Chance that a datagram is lost, each direction.", 0.0, 1.0),
    ParameterSpec("seed", 0, "Seed of every random imperfection (noise, loss, jitter).", 0, 2**31 - 1, read_only=True),
    ParameterSpec(
        "max_late_cycles", 25, "Unanswered arm states in a row tolerated before the arm stops with link_lost.", 1, 10000
    ),
    ParameterSpec(
        "kp",
        10000.0,
        "Joint PD stiffness per unit joint inertia, 1/s^2 (natural frequency squared).",
        1.0,
        1e6,
        read_only=True,
    ),
    ParameterSpec("kv", 200.0, "Joint PD damping per unit joint inertia, 1/s.", 0.0, 1e4, read_only=True),
    ParameterSpec(
        "following_error_rad",
        0.1,
        "A joint this far from its set-point stops the arm (joint_frozen / following_error), rad.",
        0.001,
        10.0,
        read_only=True,
    ),
    ParameterSpec(
        "realtime",
        True,
        "Pace the simulation by the wall clock on a SCHED_FIFO thread; false: as fast as possible, in simulated time.",
        read_only=True,
    ),
    ParameterSpec("publish_rate_hz", 100.0, "Rate of /sarathi_sim/ground_truth, Hz.", 1.0, 1000.0, read_only=True),
    ParameterSpec(
        "timing_log_period_s", 10.0, "Period of the timing log line, s; 0: never.", 0.0, 3600.0, read_only=True
    ),
    ParameterSpec(
        "initial_position_rad",
        [0.0],
        "Where every actuated joint starts, rad, in the URDF's "
        "joint order (the arm's, then the hand's); [0.0]: every joint at zero.",
        read_only=True,
    ),
)


def _initial_position(values) -> tuple[float, ...]:
    """The simulator's start position from the parameter: () (every joint at zero) for [0.0]."""
    values = tuple(float(v) for v in values)
    return () if values in ((), (0.0,)) else values


class SimulatorNode(Node):
    """The simulator's ROS interface; every algorithm is in `Simulator`."""

    def __init__(self, **kwargs) -> None:
        super().__init__("simulator", namespace=NAMESPACE, **kwargs)
        self._specs = {spec.name: spec for spec in PARAMETERS}
        for spec in PARAMETERS:
            self.declare_parameter(spec.name, spec.default, descriptor_for(spec))
        values = {name: self.get_parameter(name).value for name in self._specs}
        for name, value in values.items():
            reason = self._specs[name].check(value)
            if reason:
                raise ValueError(reason)
        urdf = values["urdf"] or str(default_urdf())
        options = SimulatorOptions(
            urdf=urdf,
            arm_port=values["arm_port"],
            hand_port=values["hand_port"],
            cycle_s=values["cycle_s"],
            encoder_noise_rad=values["encoder_noise_rad"],
            delay_s=values["delay_s"],
            delay_jitter_s=values["delay_jitter_s"],
            loss_probability=values["loss_probability"],
            seed=values["seed"],
            max_late_cycles=values["max_late_cycles"],
            kp=values["kp"],
            kv=values["kv"],
            following_error_rad=values["following_error_rad"],
            initial_position_rad=_initial_position(values["initial_position_rad"]),
        )
        paced = values["realtime"]
        self.simulator = Simulator(options, clock=time.monotonic if paced else None)
        sim = self.simulator
        self.loop = RealtimeLoop(
            options.cycle_s, sim.cycle, wait=sim.wait, poll=sim.poll, priority=LOOP_PRIORITY, paced=paced
        )
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._parameters_changed)
        self._ground_truth = self.create_publisher(JointState, "ground_truth", 10)
        self.create_service(InjectFault, "inject_fault", self._on_inject_fault)
        self.create_service(Trigger, "~/get_timing", self._on_get_timing)
        self.create_timer(1.0 / values["publish_rate_hz"], self._publish_ground_truth)
        if values["timing_log_period_s"] > 0.0:
            self.create_timer(values["timing_log_period_s"], self._log_timing)
        gc.collect()
        gc.freeze()  # what exists now is never collected: no long full collections stall the loop later
        self.loop.start()
        if paced and not self.loop.realtime:
            self.get_logger().warning(self.loop.scheduling)
        arm = f"arm server on 127.0.0.1:{sim.arm.port} ({', '.join(sim.arm_joints)})" if sim.arm else "no arm"
        hand = f"hand server on 127.0.0.1:{sim.hand.port}" if sim.hand else "no hand server (no SDH joints)"
        self.get_logger().info(
            f"simulating {urdf}: {arm}, {hand}; cycle {options.cycle_s * 1e3:g} ms, {self.loop.scheduling}"
        )

    def destroy_node(self) -> None:
        self.loop.stop()
        self.simulator.close()
        super().destroy_node()

    # -------------------------------------------------------------- callbacks
    def _check_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            reason = spec.check(parameter.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _parameters_changed(self, parameters: list[Parameter]) -> None:
        changes = {p.name: self._specs[p.name].coerce(p.value) for p in parameters if p.name in LIVE}
        if changes:
            self.simulator.configure(**changes)

    def _publish_ground_truth(self) -> None:
        if self.loop.error is not None:
            self.get_logger().error(f"the simulation stopped: {self.loop.error!r}", throttle_duration_sec=5.0)
        if self._ground_truth.get_subscription_count() == 0:
            return  # for tests and benchmarks only: nobody listens, nothing is built
        truth = self.simulator.ground_truth
        message = JointState()
        message.header.stamp = self.get_clock().now().to_msg()
        message.name = list(truth.names)
        message.position = truth.position.tolist()
        message.velocity = truth.velocity.tolist()
        message.effort = truth.effort.tolist()
        self._ground_truth.publish(message)

    def _on_inject_fault(self, request: InjectFault.Request, response: InjectFault.Response) -> InjectFault.Response:
        try:
            response.message = self.simulator.inject_fault(
                request.fault, request.target, request.value, list(request.vector), request.duration_s
            )
            response.success = True
            self.get_logger().info(f"fault {request.fault}: {response.message}")
        except FaultError as exc:
            response.success, response.message = False, str(exc)
        return response

    def _on_get_timing(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        stats = self.loop.stats()
        response.success = self.loop.running
        response.message = json.dumps(stats.as_dict())
        return response

    def _log_timing(self) -> None:
        self.get_logger().info(self.loop.stats().summary())


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    sys.setswitchinterval(0.0002)  # the real-time thread gets the GIL within 0.2 ms of asking
    node = None
    failure = ""
    try:
        node = SimulatorNode()
        if node.loop.realtime:
            # the executor thread shares the GIL with the real-time thread: just below it in SCHED_FIFO, it is
            # not preempted (by ordinary processes or a real-time client) while holding the GIL the loop needs
            set_realtime_priority(EXECUTOR_PRIORITY)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (OSError, ValueError) as exc:  # no URDF, a port in use, a bad parameter value
        failure = str(exc)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if failure:
        print(f"sarathi_sim: error: {failure}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
