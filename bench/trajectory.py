"""Trajectory generation for the KR5 sixx R850: the three timing laws against a time-optimal bound.

    ./sarathi bench trajectory [--runs N] [--seed S] [--points P] [--rough R]

Path: P (default 50) waypoints of the six arm joints along a smooth random curve
(a cubic through six seeded random configurations within 80 % of the joint range,
sampled evenly; ``--rough R`` adds R rad of Gaussian noise per waypoint and joint,
like an unsmoothed planner path: `trajectory_generator.reference`, which
``./sarathi plot trajectory`` shares). Limits: the URDF's velocity limits and the
acceleration limits the trajectory generator uses by default (2 /s x velocity,
the robot component's acceleration_ratio); ruckig's jerk limit 10 /s x acceleration.

- Timing: each generator's whole `generate` call (checks, spline, timing law,
  sampling at the 4 ms control period), median over N runs (default 50) after one
  warm-up call. Baseline: toppra used naively, as its documentation shows it —
  SplineInterpolator on the chord length, TOPPRA with its automatic grid and
  solver, `compute_trajectory(0, 0)` (ParametrizeSpline output), sampled at 4 ms.
- Duration against the bound: a lower bound on the rest-to-rest duration along
  the same spline within the same limits, by an independent numerical integration
  of the phase plane on 200,000 grid points (`trajectory_generator.bound`).
- Limit violations: each result sampled at 1 kHz; a sample violates when a joint's
  |velocity| or |acceleration| exceeds its limit by more than 1e-6 (relative),
  or leaves its position limits.

Targets: toppra median <= 20 ms, toppra within 1 % of the bound, zero violations
for every Sarathi generator. Prints a table and the paths of the plots of the 1 kHz
results (position, velocity, acceleration, jerk with the limits, and a comparison;
written to .bench/trajectory/, the same plots as `./sarathi plot trajectory`), then
as the last line one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import time

import numpy as np

from sarathi_core import plots
from sarathi_planner.trajectory_generator import reference
from sarathi_planner.trajectory_generator.bound import minimum_duration
from sarathi_planner.trajectory_generator.path import SplinePath
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path

TARGETS = {"toppra_median_ms": 20.0, "toppra_ratio_to_bound": 1.01, "violations": 0}
SLACK = 1e-6
GENERATORS = ("toppra", "spline_scaling", "ruckig")
PLOT_DIR = pathlib.Path(__file__).resolve().parent.parent / ".bench" / "trajectory"


class NaiveToppra:
    """toppra as its documentation uses it: automatic grid, solver and output spline."""

    def __init__(self) -> None:
        import toppra

        toppra.setup_logging("WARNING")

    def generate(self, waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, period_s: float):
        import toppra
        import toppra.algorithm
        import toppra.constraint

        s = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))))
        path = toppra.SplineInterpolator(s, waypoints)
        instance = toppra.algorithm.TOPPRA(
            [
                toppra.constraint.JointVelocityConstraint(velocity),
                toppra.constraint.JointAccelerationConstraint(acceleration),
            ],
            path,
        )
        trajectory = instance.compute_trajectory(0.0, 0.0)
        times = np.append(np.arange(0.0, trajectory.duration, period_s), trajectory.duration)
        return times, trajectory(times), trajectory(times, 1), trajectory(times, 2)


def violations(positions, velocities, accelerations, limits) -> tuple[int, float, float]:
    """Samples beyond a limit, and the largest |velocity| / limit and |acceleration| / limit."""
    v = np.abs(velocities) / limits.velocity
    a = np.abs(accelerations) / limits.acceleration
    outside = (positions < limits.position_lower - 1e-9) | (positions > limits.position_upper + 1e-9)
    bad = np.any((v > 1.0 + SLACK) | (a > 1.0 + SLACK) | outside, axis=1)
    return int(np.sum(bad)), float(v.max()), float(a.max())


def timed(call, runs: int) -> tuple[list[float], object]:
    result = call()  # warm-up (imports, caches)
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - start)
    return times, result


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--seed", type=int, default=reference.REFERENCE_SEED)
    parser.add_argument("--points", type=int, default=reference.REFERENCE_POINTS)
    parser.add_argument("--rough", type=float, default=0.0, help="noise per waypoint and joint, rad")
    args = parser.parse_args()

    limits = reference.arm_limits(urdf_path().read_text(), ACTIVE_JOINTS)
    waypoints = reference.reference_path(limits, args.seed, args.points, args.rough)
    path = SplinePath(waypoints, limits.position_lower, limits.position_upper)
    start = time.perf_counter()
    bound = minimum_duration(path, limits.velocity, limits.acceleration, points=200_000)
    bound_s = time.perf_counter() - start

    rows: dict[str, dict] = {}
    fines, jerk_limits = {}, {}
    for name in GENERATORS:
        plugin = reference.generator(name)
        runs = args.runs if name == "toppra" else max(5, args.runs // 5)
        times, trajectory = timed(lambda plugin=plugin: plugin.generate(waypoints, limits, 0.004), runs)
        fine = fines[name] = plugin.generate(waypoints, limits, plots.PLOT_PERIOD_S)
        jerk_limits[name] = reference.jerk_limits(plugin, limits)
        count, v_max, a_max = violations(fine.positions, fine.velocities, fine.accelerations, limits)
        rows[name] = {
            "runs": runs,
            "median_ms": statistics.median(times) * 1e3,
            "p90_ms": float(np.percentile(times, 90)) * 1e3,
            "duration_s": trajectory.duration,
            "violations": count,
            "samples": len(fine.times),
            "max_velocity_ratio": v_max,
            "max_acceleration_ratio": a_max,
        }
        if name == "ruckig":
            jerk = np.abs(np.diff(fine.accelerations, axis=0)) / plots.PLOT_PERIOD_S / jerk_limits[name]
            rows[name]["max_jerk_ratio"] = float(jerk.max())
    naive = NaiveToppra()
    times, (t, q, qd, qdd) = timed(
        lambda: naive.generate(waypoints, limits.velocity, limits.acceleration, 0.004), args.runs
    )
    _, fq, fqd, fqdd = naive.generate(waypoints, limits.velocity, limits.acceleration, 0.001)
    count, v_max, a_max = violations(fq, fqd, fqdd, limits)
    rows["baseline"] = {
        "runs": args.runs,
        "median_ms": statistics.median(times) * 1e3,
        "p90_ms": float(np.percentile(times, 90)) * 1e3,
        "duration_s": float(t[-1]),
        "violations": count,
        "samples": len(fq),
        "max_velocity_ratio": v_max,
        "max_acceleration_ratio": a_max,
    }
    for row in rows.values():
        row["ratio_to_bound"] = row["duration_s"] / bound

    shape = f", rough {args.rough} rad" if args.rough else ""
    print(
        f"Timing a {args.points}-point path of the KR5's 6 arm joints (seed {args.seed}{shape}); chord length "
        f"{path.length:.2f} rad"
    )
    print(
        f"limits: URDF velocities, accelerations 2 /s x velocity; time-optimal bound {bound:.4f} s "
        f"(phase-plane integration, 200,000 points, {bound_s:.1f} s)\n"
    )
    header = (
        f"{'generator':<34}{'median ms':>10}{'p90 ms':>9}{'duration s':>12}{'/ bound':>9}"
        f"{'violations @1kHz':>18}{'max |v|/v':>11}{'max |a|/a':>11}"
    )
    print(header)
    labels = {
        "toppra": "sarathi toppra (TOPP-RA, C2 spline)",
        "spline_scaling": "sarathi spline_scaling (thesis)",
        "ruckig": "sarathi ruckig (jerk-limited)",
        "baseline": "baseline: toppra, defaults, naive",
    }
    for name, row in rows.items():
        print(
            f"{labels[name]:<34}{row['median_ms']:>10.2f}{row['p90_ms']:>9.2f}{row['duration_s']:>12.4f}"
            f"{row['ratio_to_bound']:>9.4f}{row['violations']:>11d}/{row['samples']:<6d}"
            f"{row['max_velocity_ratio']:>11.6f}{row['max_acceleration_ratio']:>11.6f}"
        )
    print(
        f"\nruckig: max |jerk| / limit {rows['ruckig']['max_jerk_ratio']:.6f} (finite differences at 1 kHz); "
        f"medians of spline_scaling and ruckig over {rows['ruckig']['runs']} runs"
    )
    meets = (
        rows["toppra"]["median_ms"] <= TARGETS["toppra_median_ms"]
        and rows["toppra"]["ratio_to_bound"] <= TARGETS["toppra_ratio_to_bound"]
        and all(rows[n]["violations"] == 0 for n in GENERATORS)
    )
    print(
        "targets: toppra median <= 20 ms, toppra within 1 % of the bound, no violations:", "met" if meets else "NOT met"
    )
    written = plots.write_plots(
        fines,
        limits,
        ACTIVE_JOINTS,
        PLOT_DIR,
        jerk_limits,
        f"{args.points}-point path (seed {args.seed}{shape}), KR5 sixx R850 limits",
    )
    print("plots:", *written, sep="\n  ")
    figures = {
        "points": args.points,
        "dof": 6,
        "seed": args.seed,
        "rough_rad": args.rough,
        "path_length_rad": round(path.length, 4),
        "bound_duration_s": round(bound, 6),
    }
    for name, row in rows.items():
        figures.update(
            {
                f"{name}_median_ms": round(row["median_ms"], 3),
                f"{name}_p90_ms": round(row["p90_ms"], 3),
                f"{name}_runs": row["runs"],
                f"{name}_duration_s": round(row["duration_s"], 6),
                f"{name}_ratio_to_bound": round(row["ratio_to_bound"], 6),
                f"{name}_violations_1khz": row["violations"],
                f"{name}_max_velocity_ratio": round(row["max_velocity_ratio"], 9),
                f"{name}_max_acceleration_ratio": round(row["max_acceleration_ratio"], 9),
            }
        )
    figures["ruckig_max_jerk_ratio"] = round(rows["ruckig"]["max_jerk_ratio"], 9)
    figures["baseline"] = "toppra 0.6.10 defaults: SplineInterpolator, automatic gridpoints, ParametrizeSpline"
    figures["meets_targets"] = meets
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
