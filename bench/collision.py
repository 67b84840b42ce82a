"""Collision checking of the KR5 sixx R850 + SDH in the appendix B scene: Sarathi's checker
against a hand-wired python-fcl check.

    ./sarathi bench collision [--states N] [--edges E] [--seed S] [--repeats R]

Scene: table 1.2 x 1.2 x 0.01 m (top at z = 0), 0.12 m cube at (0.15, 0.15, 0.06), cylinder
r 0.12 m h 0.2 m along world y at (0.15, 0.15, 0.5), robot base at (-0.1, 0.085, 0); hand
open and held. States: N seeded uniform random configurations within the joint limits.
Edges: from random free states, a random direction, max-norm length uniform in 0.1-1.0 rad
("planner edges"), plus edges between two random free states ("long edges").

Baseline: python-fcl wired by hand (Pinocchio places the same collision geometry, one
fcl.collide per tested pair, stop at the first hit); its edge check samples every 0.05 rad
(not certified). Every accepted edge of both is re-checked exactly every 0.001 rad.
Throughputs are the best of R repeats (the machine is shared). Prints a table, then as
the last line one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time

import numpy as np

from sarathi_planner.collision.checker import CollisionChecker, keep_heap
from sarathi_planner.collision.reference import FclReference
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape
from sarathi_robot_kuka.description import ACTIVE_JOINTS, urdf_path

TARGETS = {"single_state_us": 20.0, "batch_configs_per_s": 1_000_000.0}
BASELINE_RESOLUTION_RAD = 0.05
CERTIFY_RESOLUTION_RAD = 0.001


def pose(translation, rotation=None) -> np.ndarray:
    out = np.eye(4)
    if rotation is not None:
        out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def appendix_b_scene() -> Scene:
    along_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # 90 deg about x
    return Scene(
        obstacles=(
            Obstacle("table", (Part(Shape.box(1.2, 1.2, 0.01), pose([0.0, 0.0, -0.005])),)),
            Obstacle("box", (Part(Shape.box(0.12, 0.12, 0.12), pose([0.15, 0.15, 0.06])),)),
            Obstacle("cylinder", (Part(Shape.cylinder(0.12, 0.2), pose([0.15, 0.15, 0.5], along_y)),)),
        ),
        robot_pose=pose([-0.1, 0.085, 0.0]),
    )


def best_of(repeats: int, run) -> float:
    """Shortest wall time of ``run()`` over ``repeats`` calls, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def fcl_motion_valid(reference: FclReference, a: np.ndarray, b: np.ndarray) -> bool:
    """The baseline's edge check: states every 0.05 rad (max norm), ends included."""
    count = max(1, math.ceil(float(np.max(np.abs(b - a))) / BASELINE_RESOLUTION_RAD))
    return all(reference.is_valid(a + (k / count) * (b - a)) for k in range(count + 1))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--states", type=int, default=20000)
    parser.add_argument("--edges", type=int, default=300)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    logging.getLogger("sarathi_planner.collision").setLevel(logging.ERROR)

    scene = appendix_b_scene()
    began = time.perf_counter()
    checker = CollisionChecker(str(urdf_path()), None, scene, np.zeros(13), ACTIVE_JOINTS)
    build_ms = (time.perf_counter() - began) * 1e3
    reference = FclReference(checker)
    rng = np.random.default_rng(args.seed)
    states = rng.uniform(checker.lower_limits, checker.upper_limits, (args.states, checker.dof))
    rows = [tuple(q) for q in states]  # plain sequences, as a planner would pass them

    # ---- single states
    exact = np.array([checker.is_valid(q) for q in states])
    single_s = best_of(args.repeats, lambda: [checker.is_valid(q) for q in states])
    single_list_s = best_of(1, lambda: [checker.is_valid(q) for q in rows])
    free_states, colliding_states = states[exact], states[~exact]
    free_s = best_of(args.repeats, lambda: [checker.is_valid(q) for q in free_states])
    colliding_s = best_of(args.repeats, lambda: [checker.is_valid(q) for q in colliding_states])
    base_n = min(args.states, 3000)
    base_exact = np.array([reference.is_valid(q) for q in states[:base_n]])
    base_s = best_of(1, lambda: [reference.is_valid(q) for q in states[:base_n]])
    disagreements = int((base_exact != exact[:base_n]).sum())

    # ---- batches
    checker.counters.reset()
    batch_valid = checker.check_batch(states)
    exact_fraction = checker.counters.batch_exact / len(states)
    batch_mismatch = int((batch_valid != exact).sum())
    batch_s = best_of(args.repeats, lambda: checker.check_batch(states))
    small = states[: (len(states) // 256) * 256].reshape(-1, 256, checker.dof)
    batch256_s = best_of(args.repeats, lambda: [checker.check_batch(block) for block in small])
    kept = keep_heap()  # the same with glibc keeping its freed memory (CheckerOptions.keep_heap)
    batch_kept_s = best_of(args.repeats, lambda: checker.check_batch(states)) if kept else float("nan")

    # ---- edges
    starts = free_states[: args.edges]
    planner_edges = []
    for a in starts:
        direction = rng.normal(size=checker.dof)
        b = a + rng.uniform(0.1, 1.0) * direction / np.abs(direction).max()
        planner_edges.append((a, np.clip(b, checker.lower_limits, checker.upper_limits)))
    long_edges = [(free_states[k], free_states[-1 - k]) for k in range(min(args.edges // 3, len(free_states) // 2))]
    results = {}
    for name, edges in (("planner", planner_edges), ("long", long_edges)):
        checker.counters.reset()
        ours = [checker.motion_valid(a, b) for a, b in edges]
        checks = checker.counters.edge_checks / len(edges)
        ours_s = best_of(args.repeats, lambda edges=edges: [checker.motion_valid(a, b) for a, b in edges])
        theirs = [fcl_motion_valid(reference, a, b) for a, b in edges]
        theirs_s = best_of(1, lambda edges=edges: [fcl_motion_valid(reference, a, b) for a, b in edges])
        truth = [checker.certify([a, b], CERTIFY_RESOLUTION_RAD).ok for a, b in edges]
        results[name] = {
            "edges": len(edges),
            "edges_per_s": len(edges) / ours_s,
            "state_checks_per_edge": checks,
            "accepted": sum(ours),
            "accepted_colliding": sum(1 for o, t in zip(ours, truth) if o and not t),
            "free_rejected": sum(1 for o, t in zip(ours, truth) if t and not o),
            "baseline_edges_per_s": len(edges) / theirs_s,
            "baseline_accepted": sum(theirs),
            "baseline_accepted_colliding": sum(1 for o, t in zip(theirs, truth) if o and not t),
        }

    single_us = single_s / len(states) * 1e6
    figures = {
        "states": len(states),
        "seed": args.seed,
        "colliding_fraction": round(float((~exact).mean()), 4),
        "tested_pairs": len(checker.tested_pairs),
        "build_ms": round(build_ms, 1),
        "single_state_us": round(single_us, 2),
        "single_state_free_us": round(free_s / max(1, len(free_states)) * 1e6, 2),
        "single_state_colliding_us": round(colliding_s / max(1, len(colliding_states)) * 1e6, 2),
        "single_state_tuple_us": round(single_list_s / len(states) * 1e6, 2),
        "batch_configs_per_s": round(len(states) / batch_s),
        "batch_256_configs_per_s": round(small.size / checker.dof / batch256_s),
        "batch_keep_heap_configs_per_s": round(len(states) / batch_kept_s) if kept else None,
        "batch_exact_fraction": round(exact_fraction, 4),
        "batch_mismatches": batch_mismatch,
        "edge_checks_per_s": round(results["planner"]["edges_per_s"]),
        "edge_state_checks_mean": round(results["planner"]["state_checks_per_edge"], 2),
        "edge_accepted_colliding": results["planner"]["accepted_colliding"] + results["long"]["accepted_colliding"],
        "long_edge_checks_per_s": round(results["long"]["edges_per_s"]),
        "long_edge_state_checks_mean": round(results["long"]["state_checks_per_edge"], 2),
        "baseline_single_state_us": round(base_s / base_n * 1e6, 2),
        "baseline_batch_configs_per_s": round(base_n / base_s),
        "baseline_edge_checks_per_s": round(results["planner"]["baseline_edges_per_s"]),
        "baseline_long_edge_checks_per_s": round(results["long"]["baseline_edges_per_s"]),
        "baseline_edge_accepted_colliding": results["planner"]["baseline_accepted_colliding"]
        + results["long"]["baseline_accepted_colliding"],
        "baseline_disagreements": disagreements,
        "baseline": "python-fcl 0.7 per state, same geometry and pairs; edges sampled every 0.05 rad",
    }
    figures["meets_single_state_target"] = figures["single_state_us"] <= TARGETS["single_state_us"]
    figures["meets_batch_target"] = figures["batch_configs_per_s"] >= TARGETS["batch_configs_per_s"]

    print(
        f"Collision checking, KR5 sixx R850 + SDH in the appendix B scene: {len(states)} random states "
        f"(seed {args.seed}), {figures['colliding_fraction'] * 100:.1f}% colliding"
    )
    print(
        f"{len(checker.tested_pairs)} pairs tested, {len(checker.disabled_pairs)} left out; checker built in "
        f"{build_ms:.0f} ms; best of {args.repeats} runs\n"
    )
    print(f"{'figure':<44}{'sarathi':>14}{'python-fcl':>14}")
    table = [
        ("one state, mean us (all / free / colliding)",
         f"{single_us:.1f}/{figures['single_state_free_us']:.1f}/{figures['single_state_colliding_us']:.1f}",
         f"{figures['baseline_single_state_us']:.1f}"),
        ("configurations/s, batch of all states", f"{figures['batch_configs_per_s']:,}",
         f"{figures['baseline_batch_configs_per_s']:,}"),
        ("configurations/s, batches of 256", f"{figures['batch_256_configs_per_s']:,}", ""),
        ("configurations/s, all, glibc keeping its heap", f"{figures['batch_keep_heap_configs_per_s'] or 0:,}", ""),
        ("batch states needing the exact test", f"{exact_fraction * 100:.2f}%", ""),
        ("planner edges/s (0.1-1 rad)", f"{figures['edge_checks_per_s']:,}",
         f"{figures['baseline_edge_checks_per_s']:,}"),
        ("  state checks per edge", f"{figures['edge_state_checks_mean']:.1f}", ""),
        ("long edges/s (free state to free state)", f"{figures['long_edge_checks_per_s']:,}",
         f"{figures['baseline_long_edge_checks_per_s']:,}"),
        ("  state checks per edge", f"{figures['long_edge_state_checks_mean']:.1f}", ""),
        ("accepted edges colliding at 0.001 rad", f"{figures['edge_accepted_colliding']}",
         f"{figures['baseline_edge_accepted_colliding']}"),
    ]  # fmt: skip
    for name, ours, theirs in table:
        print(f"{name:<44}{ours:>14}{theirs:>14}")
    for name, r in results.items():
        print(
            f"  {name} edges: {r['edges']}, accepted {r['accepted']} (baseline {r['baseline_accepted']}), "
            f"free at 0.001 rad but rejected {r['free_rejected']}"
        )
    print(
        f"exact state results: python-fcl disagrees on {disagreements} of {base_n}; "
        f"check_batch differs from is_valid on {batch_mismatch}"
    )
    print(
        f"targets: one state <= 20 us {'met' if figures['meets_single_state_target'] else 'NOT met'}; "
        f">= 1,000,000 configurations/s {'met' if figures['meets_batch_target'] else 'NOT met'}"
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
