"""Executing planned paths on the simulator: the time-invariant controller and trajectory tracking against stop-and-go.

    ./sarathi bench control [--motions N] [--seed S] [--no-load]

Brings up the simulator (real time, 4 ms), the robot, the path planner (appendix B
scene), the trajectory generator and the motion controller, one process each. Then
N motions between seeded random collision-free configurations of the appendix B
scene (the first from KUKA's home), each planned with `plan_path` and executed:

- sarathi: `execute_path` with `time_invariant` at its default tuning, while another
  client keeps the path planner planning (``--no-load``: not);
- baseline: the same planned path by hand — `goto_position` to each waypoint in
  turn, the robot stopping at each (accurate, slow);
- tracking: the same path with `trajectory_tracking` (timed by toppra, refined on its
  edges, interpolated every 4 ms and streamed), the planner planning meanwhile too;
- time_optimal: the same path with `time_optimal` (the time-optimal motion along the
  straight edges, rest at the corners, streamed), the planner planning meanwhile too.

The bound: the time-optimal duration of the same straight edges, rest to rest at each corner,
within the motion controller's limits at its default scaling (0.5 of the velocity limits, 2 /s
x those as accelerations): `edge_profile.EdgeTiming`. A motion that fails (e.g. a streamed
set-point the robot refuses) is counted in `failures` and left out of its controller's figures.

Figures: the tcp's distance from the planned path (the tcp of the planned straight
joint-space edges sampled every 0.5 mrad; the nearest sample, mm) over every
/joint_states sample of the motion; the final joint error; the execution time; the
achieved period of the controller's 4 ms loop (its own measurement) while the planner
plans. Prints a table, then as the last line one JSON object with every figure.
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

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 50))
ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from robot_client import Client  # noqa: E402
from sarathi_control.motion_controller.edge_profile import EdgeTiming  # noqa: E402
from sarathi_core.robot.kinematics import Kinematics  # noqa: E402
from sarathi_msgs.action import ExecutePath, GotoPosition, PlanPath  # noqa: E402
from sarathi_msgs.msg import ErrorCode, KeyPoint  # noqa: E402
from sarathi_msgs.srv import GetStatus  # noqa: E402
from sarathi_planner.collision.checker import CollisionChecker  # noqa: E402
from sarathi_planner.scene.loaders import load_scene  # noqa: E402
from sarathi_robot_kuka.description import ACTIVE_JOINTS, HOME_RAD, urdf_path  # noqa: E402
from sarathi_system import System  # noqa: E402

SCALING, ACCELERATION_RATIO = 0.5, 2.0  # the motion controller's defaults
SCENE = ROOT / "config" / "scenes" / "appendix_b" / "kuka_scene.iv"
TARGETS = {"tcp_error_max_mm": 5.0, "period_error_p99_ms": 1.0}
STREAM = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
CONFIG = """
name: bench-control
processes:
  simulator:
    command: [python, -m, sarathi_sim.node, --ros-args, -p, arm_port:=49172, -p, hand_port:=49173,
              -p, max_late_cycles:=100]
components:
  event_processor:
  robot:
    plugin: kuka_kr5_sdh
    parameters: {{host_port: 49172, kuka_kr5_sdh.hand_port: 49173}}
  path_planner:
    parameters: {{scene_file: {scene}}}
  trajectory_generator:
  interpolator:
  motion_controller:
"""


def goals(count: int, seed: int) -> list[np.ndarray]:
    """Seeded collision-free configurations of the appendix B scene, at least 1 rad apart."""
    scene = load_scene(SCENE)
    checker = CollisionChecker(
        pathlib.Path(urdf_path()).read_text(), scene.robot_pose, scene, np.array(HOME_RAD), ACTIVE_JOINTS
    )
    rng = np.random.default_rng(seed)
    lower, upper = checker.lower_limits * 0.8, checker.upper_limits * 0.8  # stay clear of A6's wind-up
    found, previous = [], np.array(HOME_RAD[:6])
    while len(found) < count:
        q = rng.uniform(lower, upper)
        if np.max(np.abs(q - previous)) > 1.0 and checker.is_valid(q) and checker.distance(q) > 0.01:
            found.append(q)
            previous = q
    return found


class TcpError:
    """Distance of tcp positions from the tcp trace of a planned joint path, m."""

    def __init__(self, kinematics: Kinematics, waypoints: np.ndarray, step_rad: float = 5e-4) -> None:
        self.kinematics = kinematics
        samples = [waypoints[0]]
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step_rad)))
            samples.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
        self.tree = cKDTree(np.array([self.tcp(q) for q in samples]))

    def tcp(self, q6: np.ndarray) -> np.ndarray:
        return self.kinematics.fk(np.concatenate((q6, np.zeros(7))), "tcp")[:3, 3]

    def of(self, states: np.ndarray) -> np.ndarray:
        return self.tree.query(np.array([self.tcp(q) for q in states]))[0]


def states_since(samples, began_s: float) -> np.ndarray:
    """The arm's positions (k, 6) of the /joint_states recorded (monotonic receipt time) at or after
    `began_s`. On a loaded machine the recording lags by seconds and then counts the motion back to
    the start as part of the next one (tcp figures of hundreds of mm)."""
    return np.array([list(m.position[:6]) for t, m in samples if t >= began_s])


def plan(client, target) -> np.ndarray:
    goal = PlanPath.Goal(key_points=[KeyPoint(type=KeyPoint.JOINT, positions=[float(v) for v in target])])
    result = client.send_goal(PlanPath, "/sarathi/plan_path", goal)[1].result
    if result.error_code.val != ErrorCode.SUCCESS:
        raise RuntimeError(f"plan_path failed: {result.error_code.message}")
    return result.path


def goto(client, q, scaling=0.5):
    goal = GotoPosition.Goal(velocity_scaling=scaling, timeout=60.0)
    goal.target.type, goal.target.positions = KeyPoint.JOINT, [float(v) for v in q]
    result = client.send_goal(GotoPosition, "/sarathi/goto_position", goal)[1].result
    if result.error_code.val != ErrorCode.SUCCESS:
        raise RuntimeError(f"goto_position failed: {result.error_code.message}")
    return result


def keep_planning(client, stop: threading.Event, counter: list) -> None:
    """Plan home -> behind the cylinder over and over (the planner's CPU load), from a fixed start."""
    start = JointState(name=list(ACTIVE_JOINTS), position=list(HOME_RAD[:6]))
    goal = PlanPath.Goal(
        key_points=[KeyPoint(type=KeyPoint.JOINT, positions=[-0.173, 0.392, -0.284, 0.041, -1.492, 0.0])],
        start_state=start,
    )
    while not stop.is_set():
        client.send_goal(PlanPath, "/sarathi/plan_path", goal)
        counter[0] += 1


def execute_and_measure(
    client, samples, path, error, into: dict, periods: list, load=None, controller: str = ""
) -> None:
    """Execute `path` (with `controller`, "" the default) while `load` = (client, counter) keeps the
    planner planning; append the tcp's largest distance from the path (m), the final joint error and the
    execution time to `into`, and the loop's period figures to `periods`."""
    stop = threading.Event()
    planner = threading.Thread(target=keep_planning, args=(load[0], stop, load[1]), daemon=True) if load else None
    if planner is not None:
        planner.start()
    began = time.monotonic()
    try:
        result = client.send_goal(
            ExecutePath, "/sarathi/execute_path", ExecutePath.Goal(path=path, controller=controller), timeout=120.0
        )[1].result
    finally:
        stop.set()
        if planner is not None:
            planner.join(10.0)
    if result.error_code.val != ErrorCode.SUCCESS:
        into["failures"].append(result.error_code.message)
        return
    states = states_since(samples, began)
    into["tcp"].append(float(np.max(error.of(states))))
    into["final"].append(result.final_position_error)
    into["time"].append(result.execution_time)
    status = client.call(GetStatus, "/sarathi/motion_controller/get_status", GetStatus.Request())
    values = {kv.key: kv.value for kv in status.components[0].values}
    periods.append(
        (
            float(values["period_error_p99_ms"]),
            float(values["period_error_max_ms"]),
            int(values["control_cycles"]),
            values["scheduling"],
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--motions", type=int, default=6)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--no-load", action="store_true")
    args = parser.parse_args()
    kinematics = Kinematics(pathlib.Path(urdf_path()).read_text())
    targets = goals(args.motions, args.seed)
    workdir = pathlib.Path(tempfile.mkdtemp(prefix="sarathi-bench-control-"))
    env = dict(os.environ, SARATHI_STATE_DIR=str(workdir / "state"))
    system = System(CONFIG.format(scene=SCENE), workdir, env)
    rows, figures = [], {"motions": args.motions, "seed": args.seed, "planner_load": not args.no_load}
    try:
        system.start()
        client, loader = Client("bench_control"), Client("bench_control_load")
        samples = client.record(JointState, "/joint_states", STREAM)
        goto(client, HOME_RAD[:6])
        ours, base, periods, plans = {"tcp": [], "final": [], "time": []}, {"tcp": [], "final": [], "time": []}, [], [0]
        streamed = {"tcp": [], "final": [], "time": []}
        edges = {"tcp": [], "final": [], "time": []}
        for record in (ours, streamed, edges):
            record["failures"] = []
        limits = kinematics.velocity_limits_rad_s[:6] * SCALING
        bound = []
        for target in targets:
            path = plan(client, target)
            waypoints = np.array([p.positions for p in path.points])
            start_q = waypoints[0]  # where the planner saw the robot (our own recording may lag behind)
            error = TcpError(kinematics, waypoints)
            loaded = None if args.no_load else (loader, plans)
            execute_and_measure(client, samples, path, error, ours, periods, loaded)
            # the baseline: back to the start, then the same path waypoint by waypoint
            goto(client, start_q)
            began = time.monotonic()
            for q in waypoints[1:]:
                last = goto(client, q)
            elapsed = time.monotonic() - began
            states = states_since(samples, began)
            base["tcp"].append(float(np.max(error.of(states))))
            base["final"].append(last.final_position_error)
            base["time"].append(elapsed)
            # trajectory tracking: back to the start, the same path timed (toppra) and streamed
            goto(client, start_q)
            execute_and_measure(client, samples, path, error, streamed, periods, loaded, "trajectory_tracking")
            # time_optimal: back to the start, the same edges timed time-optimally and streamed
            goto(client, start_q)
            execute_and_measure(client, samples, path, error, edges, periods, loaded, "time_optimal")
            bound.append(EdgeTiming(waypoints, limits, limits * ACCELERATION_RATIO).duration)
            rows.append(
                (
                    len(waypoints),
                    ours["tcp"][-1] * 1e3,
                    ours["time"][-1],
                    base["tcp"][-1] * 1e3,
                    base["time"][-1],
                    streamed["tcp"][-1] * 1e3 if streamed["tcp"] else float("nan"),
                    streamed["time"][-1] if streamed["time"] else float("nan"),
                    edges["tcp"][-1] * 1e3 if edges["tcp"] else float("nan"),
                    edges["time"][-1] if edges["time"] else float("nan"),
                    bound[-1],
                    max(periods[-1][0], periods[-2][0]),
                )
            )
        client.close()
        loader.close()
    finally:
        system.stop()

    print(
        f"\n{args.motions} planned motions in the appendix B scene, simulator at 4 ms"
        f"{'' if args.no_load else f', the planner planning meanwhile ({plans[0]} plans)'}"
    )
    print(
        f"{'waypoints':>9}  {'time_invariant tcp max mm':>25}  {'time s':>6}  {'baseline tcp max mm':>19}  "
        f"{'time s':>6}  {'tracking tcp max mm':>19}  {'time s':>6}  {'time_optimal tcp max mm':>23}  {'time s':>6}  "
        f"{'bound s':>7}  {'period p99 ms':>13}"
    )
    for row in rows:
        print(
            f"{row[0]:>9}  {row[1]:>25.2f}  {row[2]:>6.2f}  {row[3]:>19.2f}  {row[4]:>6.2f}  {row[5]:>19.2f}  "
            f"{row[6]:>6.2f}  {row[7]:>23.2f}  {row[8]:>6.2f}  {row[9]:>7.2f}  {row[10]:>13.3f}"
        )
    peak = lambda values: max(values, default=float("nan"))  # noqa: E731
    figures |= {
        "edge_bound_s_total": sum(bound),
        "time_optimal_execution_s_total": sum(edges["time"]),
        "time_optimal_ratio_to_bound": sum(edges["time"]) / sum(bound),
        "time_optimal_speedup_vs_baseline": sum(base["time"]) / sum(edges["time"]) if edges["time"] else 0.0,
        "time_optimal_tcp_error_max_mm": peak(edges["tcp"]) * 1e3,
        "time_optimal_final_joint_error_max_mrad": peak(edges["final"]) * 1e3,
        "time_invariant_ratio_to_bound": sum(ours["time"]) / sum(bound),
        "failures": {
            "time_invariant": ours["failures"],
            "trajectory_tracking": streamed["failures"],
            "time_optimal": edges["failures"],
        },
        "tcp_error_max_mm": max(ours["tcp"]) * 1e3,
        "tcp_error_median_mm": float(np.median(ours["tcp"])) * 1e3,
        "final_joint_error_max_mrad": max(ours["final"]) * 1e3,
        "execution_s_total": sum(ours["time"]),
        "baseline_tcp_error_max_mm": max(base["tcp"]) * 1e3,
        "baseline_final_joint_error_max_mrad": max(base["final"]) * 1e3,
        "baseline_execution_s_total": sum(base["time"]),
        "speedup_vs_baseline": sum(base["time"]) / sum(ours["time"]),
        "tracking_tcp_error_max_mm": peak(streamed["tcp"]) * 1e3,
        "tracking_tcp_error_median_mm": float(np.median(streamed["tcp"])) * 1e3 if streamed["tcp"] else float("nan"),
        "tracking_final_joint_error_max_mrad": peak(streamed["final"]) * 1e3,
        "tracking_execution_s_total": sum(streamed["time"]),
        "period_error_p99_ms": max(p[0] for p in periods),
        "period_error_max_ms": max(p[1] for p in periods),
        "control_cycles": sum(p[2] for p in periods),
        "scheduling": periods[0][3],
        "plans_meanwhile": plans[0],
        "targets": TARGETS,
    }
    print(
        f"\ntcp off the planned path: max {figures['tcp_error_max_mm']:.2f} mm (target <= 5 mm); final joint "
        f"error max {figures['final_joint_error_max_mrad']:.2f} mrad; {figures['speedup_vs_baseline']:.2f}x "
        f"faster than stop-and-go; trajectory tracking: tcp max {figures['tracking_tcp_error_max_mm']:.2f} mm, "
        f"final {figures['tracking_final_joint_error_max_mrad']:.2f} mrad, "
        f"{figures['tracking_execution_s_total']:.2f} s "
        f"in all; control period error p99 {figures['period_error_p99_ms']:.3f} ms, max "
        f"{figures['period_error_max_ms']:.3f} ms ({figures['scheduling']})"
    )
    print(json.dumps(figures, sort_keys=True))


if __name__ == "__main__":
    main()
