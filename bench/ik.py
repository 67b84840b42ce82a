"""Inverse kinematics of the KR5 sixx R850 + SDH tcp: Sarathi's solver against a baseline.

    ./sarathi bench ik [--poses N] [--seed S] [--home] [--baseline-seeds K] [--no-baseline]

Targets: the tcp poses of N random configurations within the limits (seeded); each
solve starts from another random configuration (``--home``: from KUKA's home).
Baseline: scipy.optimize.least_squares ('trf', the joint limits as bounds, the
analytic Jacobian from Pinocchio) on the same residual, from the same seed, then
from random configurations up to K seeds. A solve succeeds when the solution,
checked by an independent FK, is within the limits and within 0.1 mm / 1 mrad.
Prints a table, then as the last line one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from sarathi_core.robot.kinematics import Kinematics, NoIkSolutionError
from sarathi_robot_kuka.description import ACTIVE_JOINTS, HOME_RAD, urdf_path

PTOL_M, OTOL_RAD = 1e-4, 1e-3
TARGETS = {"success_rate": 0.99, "median_ms": 1.0, "max_position_error_mm": 0.1, "max_orientation_error_mrad": 1.0}


class Baseline:
    """least_squares on r(q) = [p(q) - p*, log3(R*^T R(q))] over the arm joints."""

    def __init__(self, kin: Kinematics) -> None:
        self.model = pin.buildModelFromUrdf(str(urdf_path()), mimic=True)
        self.data = self.model.createData()
        self.fid = self.model.getFrameId("tcp")
        self.lo, self.hi = kin.lower_limits_rad[:6], kin.upper_limits_rad[:6]

    def solve(
        self, target: np.ndarray, seed: np.ndarray, rng: np.random.Generator, max_seeds: int
    ) -> np.ndarray | None:
        q_full = seed.copy()
        rot_t, pos_t = target[:3, :3], target[:3, 3]

        def place(qa):
            q_full[:6] = qa
            pin.forwardKinematics(self.model, self.data, q_full)
            return pin.updateFramePlacement(self.model, self.data, self.fid)

        def residual(qa):
            placement = place(qa)
            return np.concatenate((placement.translation - pos_t, pin.log3(rot_t.T @ placement.rotation)))

        def jacobian(qa):
            placement = place(qa)
            jac = pin.computeFrameJacobian(self.model, self.data, q_full, self.fid, pin.LOCAL)[:, :6]
            rot = placement.rotation
            return np.vstack((rot @ jac[:3], pin.Jlog3(rot_t.T @ rot) @ jac[3:]))

        start = np.clip(seed[:6], self.lo, self.hi)
        for _ in range(max_seeds):
            fit = least_squares(residual, start, jac=jacobian, bounds=(self.lo, self.hi), method="trf",
                                xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=100)  # fmt: skip
            r = fit.fun
            if np.linalg.norm(r[:3]) <= PTOL_M and np.linalg.norm(r[3:]) <= OTOL_RAD:
                q = seed.copy()
                q[:6] = fit.x
                return q
            start = rng.uniform(self.lo, self.hi)
        return None


def check(kin: Kinematics, q: np.ndarray | None, target: np.ndarray) -> tuple[bool, float, float]:
    """Success (limits and tolerances), position error mm, orientation error mrad, by FK."""
    if q is None:
        return False, float("nan"), float("nan")
    reached = kin.fk(q)
    e_pos = float(np.linalg.norm(reached[:3, 3] - target[:3, 3]))
    e_rot = float(np.linalg.norm(pin.log3(reached[:3, :3].T @ target[:3, :3])))
    ok = kin.within_limits(q) and e_pos <= PTOL_M and e_rot <= OTOL_RAD
    return ok, e_pos * 1e3, e_rot * 1e3


def summary(times_s: list[float], results: list[tuple[bool, float, float]]) -> dict[str, float]:
    ms = np.array(times_s) * 1e3
    good = [r for r in results if r[0]]
    pos = [r[1] for r in good] or [float("nan")]
    rot = [r[2] for r in good] or [float("nan")]
    return {
        "success_rate": len(good) / len(results),
        "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
        "median_position_error_mm": float(np.median(pos)), "max_position_error_mm": float(np.max(pos)),
        "median_orientation_error_mrad": float(np.median(rot)), "max_orientation_error_mrad": float(np.max(rot)),
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--poses", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=850)
    parser.add_argument("--home", action="store_true", help="start every solve from KUKA's home")
    parser.add_argument("--baseline-seeds", type=int, default=10)
    parser.add_argument("--no-baseline", action="store_true")
    args = parser.parse_args()

    t0 = time.perf_counter()
    kin = Kinematics(urdf_path(), active_joints=ACTIVE_JOINTS)
    kin.prepare()  # the tcp's stored start configurations
    warmup_ms = (time.perf_counter() - t0) * 1e3

    rng = np.random.default_rng(args.seed)
    targets = [kin.fk(kin.random_configuration(rng)) for _ in range(args.poses)]
    seeds = [np.array(HOME_RAD) if args.home else kin.random_configuration(rng) for _ in range(args.poses)]

    times, results, seeds_tried = [], [], []
    for target, seed in zip(targets, seeds):
        start = time.perf_counter()
        try:
            solution = kin.ik(target, seed=seed)
        except NoIkSolutionError:
            solution = None
        times.append(time.perf_counter() - start)
        results.append(check(kin, None if solution is None else solution.q, target))
        seeds_tried.append(0 if solution is None else solution.seeds_tried)
    ours = summary(times, results)

    base = None
    if not args.no_baseline:
        baseline, base_rng = Baseline(kin), np.random.default_rng(args.seed + 1)
        times, results = [], []
        for target, seed in zip(targets, seeds):
            start = time.perf_counter()
            q = baseline.solve(target, seed, base_rng, args.baseline_seeds)
            times.append(time.perf_counter() - start)
            results.append(check(kin, q, target))
        base = summary(times, results)

    start_from = "KUKA home" if args.home else "another random configuration"
    print(f"IK of the tcp: {args.poses} random reachable poses (seed {args.seed}), each from {start_from}")
    print(f"tolerances 0.1 mm / 1 mrad; one-off model + sample table: {warmup_ms:.0f} ms\n")
    header = f"{'solver':<34}{'success':>9}{'median ms':>11}{'p99 ms':>9}{'pos mm med/max':>18}{'rot mrad med/max':>19}"
    print(header)
    rows = [("sarathi LM + limits + seed table", ours)]
    if base is not None:
        rows.append((f"baseline scipy least_squares x{args.baseline_seeds}", base))
    for name, s in rows:
        print(f"{name:<34}{s['success_rate'] * 100:>8.1f}%{s['median_ms']:>11.3f}{s['p99_ms']:>9.2f}"
              f"{s['median_position_error_mm']:>9.4f}/{s['max_position_error_mm']:<8.4f}"
              f"{s['median_orientation_error_mrad']:>10.4f}/{s['max_orientation_error_mrad']:<8.4f}")  # fmt: skip
    print(
        f"\nsarathi: {statistics.mean(seeds_tried):.2f} seeds per solve on average, "
        f"{sum(1 for n in seeds_tried if n == 1) / len(seeds_tried) * 100:.0f}% solved from the given seed"
    )
    meets = (ours["success_rate"] >= TARGETS["success_rate"] and ours["median_ms"] <= TARGETS["median_ms"]
             and ours["max_position_error_mm"] <= TARGETS["max_position_error_mm"]
             and ours["max_orientation_error_mrad"] <= TARGETS["max_orientation_error_mrad"])  # fmt: skip
    print("targets: success >= 99 %, median <= 1 ms, errors <= 0.1 mm / 1 mrad:", "met" if meets else "NOT met")
    figures = {"poses": args.poses, "seed": args.seed, "start": "home" if args.home else "random",
               **{k: round(v, 6) for k, v in ours.items()}, "warmup_ms": round(warmup_ms, 1),
               "mean_seeds_tried": round(statistics.mean(seeds_tried), 3)}  # fmt: skip
    if base is not None:
        figures.update({f"baseline_{k}": round(v, 6) for k, v in base.items()})
        figures["baseline"] = f"scipy.optimize.least_squares trf, bounds, up to {args.baseline_seeds} seeds"
    figures["meets_targets"] = meets
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
