"""Sarathi as a service on the simulator: latencies of the public interface, start-up, the estimator
and the payload estimate.

    ./sarathi bench service [--motions N] [--calls N]

Brings up the whole graph of config/sim.yaml (simulator, every component, the appendix B
scene; one process per component) and measures, each next to its baseline:

- start-up: the config read -> every component active, s;
- goal acceptance: `move_to` (plan only) sent -> its acceptance received, ms, and sent -> the
  command processor's acceptance stamp (the answer's `stamp`: the server's side alone); baseline: a
  plain service round trip to the same system (the robot's `/sarathi/get_position`) and one to the
  command processor itself (`get_status`, its process and executor), ms. Measured before the
  bench subscribes to its 250 Hz streams (~1000 messages/s taken in Python would delay the answers
  in the bench's own process, not in Sarathi);
- goal -> first motion command: `move_to` sent (home <-> behind the cylinder, planned in the
  appendix B scene, timed, executed) -> the first `/sarathi/robot/command` the robot receives, ms;
  baseline: the same motion hand-wired by a client (`plan_path`, then `execute_path`);
- `get_status` (the event processor's) latency while idle (baseline), while planning and while
  moving, ms: a second client calls it back to back during the motions;
- the estimator: RMS error of `/sarathi/joint_estimate` and of the raw `/joint_states` against the
  simulator's ground truth during the motions, mrad, with 1 mrad encoder noise; in all, and
  split into the samples at rest (every joint slower than 0.01 rad/s) and in motion (where a
  millisecond of stamp offset against the ground truth is a milliradian at 1 rad/s);
- the payload: 2 kg attached at a known offset on the flange, the arm held in four poses, the
  parameter estimator's mass error, %.

Targets (issue 6): acceptance <= 20 ms, goal -> first command <= 150 ms, get_status <= 50 ms,
estimate better than raw, payload error <= 5 %. Prints a table, then as the last line one JSON
object with every figure.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import tempfile
import threading
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
# never meet a system that is running; the status poller's process (spawned) inherits the domain
os.environ["ROS_DOMAIN_ID"] = os.environ.setdefault("SARATHI_BENCH_DOMAIN", str(150 + os.getpid() % 50))

from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from robot_client import Client  # noqa: E402
from sarathi_core.cli.demo import BEHIND_CYLINDER, HOME  # noqa: E402
from sarathi_msgs.action import ExecutePath, GotoPosition, MoveTo, PlanPath  # noqa: E402
from sarathi_msgs.msg import ErrorCode, JointCommand, JointEstimate, KeyPoint, PayloadEstimate  # noqa: E402
from sarathi_msgs.srv import GetPosition, GetStatus, InjectFault  # noqa: E402
from sarathi_sim.ports import free_udp_ports  # noqa: E402
from sarathi_system import System  # noqa: E402
from test_estimator import errors_from_truth, rms  # noqa: E402
from test_parameter_estimator import MASS_KG, OFFSET_M, POSES, estimate_after  # noqa: E402

TARGETS = {"accept_p99_ms": 20.0, "first_command_median_ms": 150.0, "get_status_p99_ms": 50.0, "payload_error_pct": 5.0}
STREAM = QoSProfile(depth=20000, reliability=ReliabilityPolicy.BEST_EFFORT)
NOISE_RAD = 0.001


def config() -> str:
    """config/sim.yaml on free ports, with encoder noise and a long payload window."""
    arm, hand = free_udp_ports(2)
    text = (ROOT / "config" / "sim.yaml").read_text()
    for old, new in (
        ("49152", str(arm)),
        ("49153", str(hand)),
        ("config/scenes/", f"{ROOT}/config/scenes/"),
        ("  estimator:\n", f"  estimator:\n    parameters: {{kalman.measurement_noise_rad: {NOISE_RAD}}}\n"),
        ("max_late_cycles:=100,", f"max_late_cycles:=100, -p, encoder_noise_rad:={NOISE_RAD},"),
        ("  parameter_estimator:\n", "  parameter_estimator:\n    parameters: {window_s: 30.0}\n"),
    ):
        assert old in text, f"config/sim.yaml changed: no {old!r}"
        text = text.replace(old, new)
    return text.replace("name: sim", "name: bench-service")


def percentile(values, q) -> float:
    return float(np.percentile(values, q)) if len(values) else float("nan")


def joint_goal(q) -> KeyPoint:
    return KeyPoint(type=KeyPoint.JOINT, positions=[float(v) for v in q])


def accept_ms(client, goal) -> tuple[float, object]:
    """Time from sending `goal` to move_to to its acceptance received, ms, and the goal handle."""
    latency, _, handle = accept_times(client, goal)
    return latency, handle


def accept_times(client, goal) -> tuple[float, float, object]:
    """(sent -> acceptance received, sent -> the server's acceptance stamp) in ms, and the goal handle."""
    action = client.action_client(MoveTo, "/sarathi/move_to")
    done, holder = threading.Event(), {}
    sent_wall = time.time()  # the server stamps its acceptance with the system clock
    began = time.perf_counter()
    future = action.send_goal_async(goal)
    future.add_done_callback(lambda f: (holder.update(handle=f.result(), t=time.perf_counter()), done.set()))
    if not done.wait(10.0):
        raise RuntimeError("move_to did not answer the goal within 10 s")
    if not holder["handle"].accepted:
        raise RuntimeError("move_to rejected the goal")
    handle = holder["handle"]
    stamped = handle.stamp.sec + 1e-9 * handle.stamp.nanosec
    return 1e3 * (holder["t"] - began), 1e3 * (stamped - sent_wall), handle


def first_command_ms(commands: list, sent: float, timeout_s: float = 10.0) -> float:
    """ms from `sent` (monotonic s) to the first robot command received after it."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        later = [t for t, _ in list(commands) if t >= sent]
        if later:
            return 1e3 * (later[0] - sent)
        time.sleep(0.002)
    raise RuntimeError("no robot command within 10 s of the goal")


def stage_ms(stages: dict, sent: float) -> dict:
    """ms from `sent` to the first message after it on each recorded stage topic (NaN if none)."""
    return {
        name: next((1e3 * (t - sent) for t, _ in list(messages) if t >= sent), float("nan"))
        for name, messages in stages.items()
    }


def check(result, what: str) -> None:
    if result.error_code.val != ErrorCode.SUCCESS:
        raise RuntimeError(f"{what} failed: {result.error_code.message} ({result.error_code.hint})")


STAGES = ("idle", "planning", "moving")


def _poll_status(stage, stop, out) -> None:
    """In a process of its own (this one's GIL is busy decoding four 250 Hz streams): call the
    event processor's get_status back to back; put (stage, ms) of every call made within one stage."""
    client = Client("bench_service_status")
    try:
        while not stop.is_set():
            before, began = stage.value, time.perf_counter()
            client.call(GetStatus, "/sarathi/event_processor/get_status", GetStatus.Request())
            if stage.value == before:
                out.put((STAGES[before], 1e3 * (time.perf_counter() - began)))
            time.sleep(0.01)
    finally:
        client.close()
        out.put(None)


class StatusPoller:
    """A second client, in its own process, calling get_status back to back; latencies by stage."""

    def __init__(self) -> None:
        import multiprocessing

        spawn = multiprocessing.get_context("spawn")
        self._stage, self._stop, self._out = spawn.Value("i", 0), spawn.Event(), spawn.Queue()
        self._process = spawn.Process(target=_poll_status, args=(self._stage, self._stop, self._out), daemon=True)
        self.latencies: dict[str, list[float]] = {name: [] for name in STAGES}

    @property
    def stage(self) -> str:
        return STAGES[self._stage.value]

    @stage.setter
    def stage(self, name: str) -> None:
        self._stage.value = STAGES.index(name)

    def start(self) -> None:
        self._process.start()

    def close(self) -> None:
        if not self._process.is_alive() and self._process.exitcode is None:
            return  # never started
        self._stop.set()
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline:
            try:
                item = self._out.get(timeout=1.0)
            except Exception:  # queue.Empty: the process may have died
                if not self._process.is_alive():
                    break
                continue
            if item is None:
                break
            self.latencies[item[0]].append(item[1])
        self._process.join(5.0)
        if self._process.is_alive():
            self._process.kill()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--motions", type=int, default=4, help="move_to motions (and as many hand-wired)")
    parser.add_argument("--calls", type=int, default=100, help="plan-only goals and baseline service calls")
    args = parser.parse_args()
    workdir = pathlib.Path(tempfile.mkdtemp(prefix="sarathi-bench-service-"))
    env = dict(os.environ, SARATHI_STATE_DIR=str(workdir / "state"))
    system = System(config(), workdir, env)
    figures: dict = {"motions": args.motions, "calls": args.calls}
    client = poller = None
    try:
        began = time.monotonic()
        system.start()
        figures["startup_s"] = round(time.monotonic() - began, 2)
        client, poller = Client("bench_service"), StatusPoller()
        goto = GotoPosition.Goal(velocity_scaling=0.5, timeout=60.0)
        goto.target = joint_goal(HOME)
        check(client.send_goal(GotoPosition, "/sarathi/goto_position", goto)[1].result, "goto home")

        # acceptance, next to a plain service round trip
        ping, own = [], []  # the robot's get_position; the command processor's own get_status
        client.call(GetPosition, "/sarathi/get_position", GetPosition.Request())  # the clients made and
        client.call(GetStatus, "/sarathi/command_processor/get_status", GetStatus.Request())  # matched first
        for _ in range(args.calls):
            t0 = time.perf_counter()
            client.call(GetPosition, "/sarathi/get_position", GetPosition.Request())
            t1 = time.perf_counter()
            client.call(GetStatus, "/sarathi/command_processor/get_status", GetStatus.Request())
            ping.append(1e3 * (t1 - t0))
            own.append(1e3 * (time.perf_counter() - t1))
        accepts, stamped = [], []
        for _ in range(args.calls):
            latency, at_server, handle = accept_times(
                client, MoveTo.Goal(key_points=[joint_goal(BEHIND_CYLINDER)], plan_only=True)
            )
            accepts.append(latency)
            stamped.append(at_server)
            check(client.result(handle), "move_to plan-only")

        commands = client.record(JointCommand, "/sarathi/robot/command", STREAM)
        raw = client.record(JointState, "/joint_states", STREAM)
        estimates = client.record(JointEstimate, "/sarathi/joint_estimate", STREAM)
        truth = client.record(JointState, "/sarathi_sim/ground_truth", STREAM)
        payloads = client.record(PayloadEstimate, "/sarathi/payload_estimate")
        # where the time to the first command goes: the path planned, the trajectory timed, the motion
        # controller's re-checked path (active), the first command
        stages = {
            "planned": client.record(JointTrajectory, "/sarathi/planned_path", 100),
            "timed": client.record(JointTrajectory, "/sarathi/trajectory", 100),
            "active": client.record(JointTrajectory, "/sarathi/active_trajectory", 100),
        }
        breakdown: list[dict] = []
        poller.start()
        time.sleep(1.0)  # the recordings matched; idle samples

        # goal -> first command: move_to, next to the hand-wired plan_path + execute_path
        ours, wired, planning_s = [], [], []
        estimate_from = time.monotonic()
        for k in range(args.motions):
            target = BEHIND_CYLINDER if k % 2 == 0 else HOME
            poller.stage = "planning"
            goal = MoveTo.Goal(key_points=[joint_goal(target)], velocity_scaling=0.5, acceleration_scaling=0.5)
            sent = time.monotonic()
            _, handle = accept_ms(client, goal)
            ours.append(first_command_ms(commands, sent))
            poller.stage = "moving"
            result = client.result(handle, timeout=120.0)
            check(result, "move_to")
            breakdown.append(stage_ms(stages, sent))  # after: a path controller's trajectory comes later
            planning_s.append(result.planning_time)
            poller.stage = "idle"
            back = HOME if k % 2 == 0 else BEHIND_CYLINDER  # the same motion, by hand
            goto.target = joint_goal(back)
            check(client.send_goal(GotoPosition, "/sarathi/goto_position", goto)[1].result, "goto")
            sent = time.monotonic()
            planned = client.send_goal(PlanPath, "/sarathi/plan_path", PlanPath.Goal(key_points=[joint_goal(target)]))[
                1
            ].result
            check(planned, "plan_path")
            handle = client.start_goal(
                ExecutePath,
                "/sarathi/execute_path",
                ExecutePath.Goal(path=planned.path, velocity_scaling=0.5, acceleration_scaling=0.5),
            )
            wired.append(first_command_ms(commands, sent))
            check(client.result(handle, timeout=120.0), "execute_path")
        estimate_until = time.monotonic()
        poller.close()
        poller_latencies, poller = poller.latencies, None

        # the estimator against the raw joint states, both against the ground truth
        window = lambda samples: [m for t, m in list(samples) if estimate_from <= t <= estimate_until]  # noqa: E731
        true = window(truth)
        raw_error, raw_speed = errors_from_truth(window(raw), true)
        estimate_error, estimate_speed = errors_from_truth(window(estimates), true)

        # the payload: attached, held still in a few poses (encoder noise as a real arm's, 0.02 mrad: at
        # 1 mrad no sample counts as at rest)
        noise = Parameter(
            name="encoder_noise_rad", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=2e-5)
        )
        client.call(SetParameters, "/sarathi_sim/simulator/set_parameters", SetParameters.Request(parameters=[noise]))
        attached = client.call(
            InjectFault,
            "/sarathi_sim/inject_fault",
            InjectFault.Request(fault="attach_payload", value=MASS_KG, vector=OFFSET_M),
        )
        if not attached.success:
            raise RuntimeError(f"attach_payload failed: {attached.message}")
        client.call(Trigger, "/sarathi/parameter_estimator/reset", Trigger.Request())
        now = lambda: client.node.get_clock().now().nanoseconds * 1e-9  # noqa: E731
        for target in POSES:
            goto.target = joint_goal(target)
            check(client.send_goal(GotoPosition, "/sarathi/goto_position", goto)[1].result, "goto pose")
            time.sleep(1.0)
        payload = estimate_after(payloads, now() - 0.3)
        payload_error_pct = 100.0 * abs(payload.mass - MASS_KG) / MASS_KG
    finally:
        if poller is not None:
            poller.close()
        if client is not None:
            client.close()
        system.stop()

    figures.update(
        {
            "service_call_median_ms": round(percentile(ping, 50), 2),
            "service_call_p99_ms": round(percentile(ping, 99), 2),
            "processor_service_median_ms": round(percentile(own, 50), 2),
            "processor_service_p99_ms": round(percentile(own, 99), 2),
            "accept_median_ms": round(percentile(accepts, 50), 2),
            "accept_p99_ms": round(percentile(accepts, 99), 2),
            "accept_max_ms": round(max(accepts), 2),
            "accept_server_median_ms": round(percentile(stamped, 50), 2),
            "accept_server_p99_ms": round(percentile(stamped, 99), 2),
            "first_command_median_ms": round(percentile(ours, 50), 1),
            "first_command_max_ms": round(max(ours), 1),
            "wired_first_command_median_ms": round(percentile(wired, 50), 1),
            "wired_first_command_max_ms": round(max(wired), 1),
            "planning_median_ms": round(1e3 * percentile(planning_s, 50), 1),
            **{
                f"{name}_after_median_ms": round(percentile([b[name] for b in breakdown], 50), 1)
                for name in ("planned", "timed", "active")
            },
            "payload_mass_kg": round(payload.mass, 4),
            "payload_error_pct": round(payload_error_pct, 2),
            "estimate_rms_mrad": round(1e3 * rms(estimate_error), 3),
            "raw_rms_mrad": round(1e3 * rms(raw_error), 3),
            "estimate_rest_rms_mrad": round(1e3 * rms(estimate_error[estimate_speed < 0.01]), 3),
            "raw_rest_rms_mrad": round(1e3 * rms(raw_error[raw_speed < 0.01]), 3),
            "estimate_moving_rms_mrad": round(1e3 * rms(estimate_error[estimate_speed >= 0.01]), 3),
            "raw_moving_rms_mrad": round(1e3 * rms(raw_error[raw_speed >= 0.01]), 3),
        }
    )
    for stage, values in poller_latencies.items():
        figures[f"get_status_{stage}_median_ms"] = round(percentile(values, 50), 2)
        figures[f"get_status_{stage}_p99_ms"] = round(percentile(values, 99), 2)
        figures[f"get_status_{stage}_calls"] = len(values)
    busy = poller_latencies["planning"] + poller_latencies["moving"]
    figures["get_status_p99_ms"] = round(percentile(busy, 99), 2)

    print(f"\nSarathi as a service: config/sim.yaml, {args.motions} motions each way, {args.calls} calls\n")
    rows = [
        ("start-up, config -> all active", f"{figures['startup_s']:.2f} s", "", "< 10 s"),
        (
            "goal acceptance (move_to) median / p99",
            f"{figures['accept_median_ms']:.1f} / {figures['accept_p99_ms']:.1f} ms",
            f"{figures['service_call_median_ms']:.1f} / {figures['service_call_p99_ms']:.1f} ms (service call)",
            "<= 20 ms",
        ),
        (
            "  accepted at the server median / p99",
            f"{figures['accept_server_median_ms']:.1f} / {figures['accept_server_p99_ms']:.1f} ms",
            f"{figures['processor_service_median_ms']:.1f} / {figures['processor_service_p99_ms']:.1f} ms "
            "(its get_status)",
            "",
        ),
        (
            "goal -> first command median / max",
            f"{figures['first_command_median_ms']:.0f} / {figures['first_command_max_ms']:.0f} ms",
            f"{figures['wired_first_command_median_ms']:.0f} / {figures['wired_first_command_max_ms']:.0f} ms"
            " (hand-wired)",
            "<= 150 ms",
        ),
        ("  of which planning (median)", f"{figures['planning_median_ms']:.0f} ms", "", ""),
        (
            "  path / trajectory / active out after",
            f"{figures['planned_after_median_ms']:.0f} / {figures['timed_after_median_ms']:.0f} / "
            f"{figures['active_after_median_ms']:.0f} ms",
            "(medians)",
            "",
        ),
        (
            "get_status p99: planning / moving",
            f"{figures['get_status_planning_p99_ms']:.1f} / {figures['get_status_moving_p99_ms']:.1f} ms",
            f"{figures['get_status_idle_p99_ms']:.1f} ms (idle)",
            "<= 50 ms",
        ),
        (
            "joint position RMS vs ground truth",
            f"{figures['estimate_rms_mrad']:.3f} mrad (estimate)",
            f"{figures['raw_rms_mrad']:.3f} mrad (raw /joint_states)",
            "estimate < raw",
        ),
        (
            "  at rest / in motion",
            f"{figures['estimate_rest_rms_mrad']:.3f} / {figures['estimate_moving_rms_mrad']:.3f} mrad",
            f"{figures['raw_rest_rms_mrad']:.3f} / {figures['raw_moving_rms_mrad']:.3f} mrad",
            "",
        ),
        ("payload 2 kg: mass error", f"{figures['payload_error_pct']:.2f} %", "", "<= 5 %"),
    ]
    print(f"{'figure':<42}{'sarathi':<26}{'baseline':<36}{'target'}")
    for row in rows:
        print(f"{row[0]:<42}{row[1]:<26}{row[2]:<36}{row[3]}")
    figures["meets_targets"] = bool(
        figures["accept_p99_ms"] <= TARGETS["accept_p99_ms"]
        and figures["first_command_median_ms"] <= TARGETS["first_command_median_ms"]
        and figures["get_status_p99_ms"] <= TARGETS["get_status_p99_ms"]
        and figures["estimate_rms_mrad"] < figures["raw_rms_mrad"]
        and figures["payload_error_pct"] <= TARGETS["payload_error_pct"]
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
