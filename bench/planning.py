"""Path planning of the KR5 sixx R850 + SDH: Sarathi's planner against two hand-wired peers.

    ./sarathi bench planning [--pairs N] [--seed S] [--time-limit T] [--scenes a,b] [--no-pyroboplan]
                             [--scaling-pairs M] [--plot PATH]

Scenes: the thesis's appendix B scene (its Open Inventor files), a cage around the arm
(thesis figure 6.3) and a shelf (config/scenes). Hand open and held. Problems: per scene
N seeded start/goal pairs of collision-free configurations, uniform within the joint
limits, whose straight joint-space line is NOT free (the trivially free pairs are
counted and skipped: any planner answers them with one edge check).

Planners, each timed per problem for solve + simplification together, one process each:
- sarathi: the path planner's plugin (default rrt_connect: OMPL RRTConnect, certified
  edges, Sarathi's shortcutter), exactly as the node calls it;
- fcl_baseline: OMPL RRTConnect wired by hand — a per-state python-fcl check on the same
  geometry and pairs, OMPL's default motion resolution, `simplifySolution(time left)`;
- pyroboplan: pyroboplan 1.3.1 RRT-Connect + `shortcut_path` as shipped, in a venv of its
  own (it pins Pinocchio 4.0; made on first use under .bench/).

Every returned path of every planner is re-checked with the exact pairwise check every
2 mrad (`CollisionChecker.certify`); `colliding_paths` counts those that fail.
Also: configurations checked per second (single, batched), planning time against the
number of obstacles (1-1000 small boxes added to the appendix B scene) and with the
cylinder replaced by a 100,000-triangle mesh. Prints tables, then as the last line one
JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import logging
import pathlib
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from peers import pyroboplan_venv  # noqa: E402

from sarathi_core.framework.errors import SarathiError  # noqa: E402
from sarathi_core.framework.plugins import PluginContext, load_plugin_class  # noqa: E402
from sarathi_planner.collision.checker import CollisionChecker  # noqa: E402
from sarathi_planner.collision.reference import FclReference  # noqa: E402
from sarathi_planner.path_planner.interface import PlannerPlugin, PlanningProblem  # noqa: E402
from sarathi_planner.path_planner.simplify import path_length  # noqa: E402
from sarathi_planner.scene.loaders import load_scene  # noqa: E402
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape  # noqa: E402
from sarathi_robot_kuka.description import ACTIVE_JOINTS, HOME_RAD, JOINT_NAMES, urdf_path  # noqa: E402

SCENES = {
    "appendix_b": ROOT / "config" / "scenes" / "appendix_b" / "kuka_scene.iv",
    "cage": ROOT / "config" / "scenes" / "cage.yaml",
    "shelf": ROOT / "config" / "scenes" / "shelf.yaml",
}
TARGETS = {
    "success_rate": 0.99,
    "appendix_b_median_ms": 10.0,
    "speedup": 5.0,
    "colliding_paths": 0,
    "batch_configs_per_s": 1_000_000.0,
    "single_state_us": 20.0,
}
RECHECK_RAD = 0.002
URDF = pathlib.Path(urdf_path()).read_text()


# ---------------------------------------------------------------- problems
def checker_for(scene: Scene) -> CollisionChecker:
    return CollisionChecker(URDF, scene.robot_pose, scene, np.array(HOME_RAD), ACTIVE_JOINTS)


def problems(checker: CollisionChecker, count: int, seed: int) -> tuple[list[tuple[np.ndarray, np.ndarray]], int]:
    """`count` (start, goal) pairs whose straight edge is blocked, and how many free ones were skipped."""
    rng = np.random.default_rng(seed)
    lower, upper = checker.lower_limits, checker.upper_limits
    pairs, skipped = [], 0
    while len(pairs) < count:
        a, b = rng.uniform(lower, upper, size=(2, checker.dof))
        if not (checker.is_valid(a) and checker.is_valid(b)):
            continue
        if checker.motion_valid(a, b):
            skipped += 1
        else:
            pairs.append((a, b))
    return pairs, skipped


# ---------------------------------------------------------------- planners
class Outcome:
    """One planner on one problem set: times (s), paths (None when unsolved)."""

    def __init__(self, name: str) -> None:
        self.name, self.times, self.paths = name, [], []

    def add(self, seconds: float, path: np.ndarray | None) -> None:
        self.times.append(seconds)
        self.paths.append(path)

    def summary(self, checker: CollisionChecker, time_limit_s: float) -> dict:
        solved = [p is not None and t <= time_limit_s for p, t in zip(self.paths, self.times)]
        ms = np.array(self.times) * 1e3
        colliding = sum(1 for p in self.paths if p is not None and not checker.certify(p, RECHECK_RAD).ok)
        lengths = [path_length(p) for p in self.paths if p is not None]
        return {
            "success_rate": float(np.mean(solved)),
            "median_ms": float(np.median(ms)),
            "p95_ms": float(np.percentile(ms, 95)),
            "path_length_rad": float(np.median(lengths)) if lengths else 0.0,
            "colliding_paths": colliding,
            "returned_paths": len(lengths),
        }


def run_sarathi(plugin: str, checker: CollisionChecker, pairs, time_limit_s: float) -> Outcome:
    cls, _ = load_plugin_class("sarathi.planners", plugin, PlannerPlugin)
    planner = cls()
    planner.configure(
        PluginContext(
            "path_planner",
            {s.name: s.default for s in cls.parameters},
            pathlib.Path(tempfile.gettempdir()),
            logging.getLogger("bench"),
        )
    )
    planner.activate()
    outcome = Outcome(f"sarathi {plugin}")
    lower, upper = checker.lower_limits, checker.upper_limits
    for a, b in pairs:
        problem = PlanningProblem(a, b[None], lower, upper, checker, time_limit_s, True, 0, ACTIVE_JOINTS)
        began = time.perf_counter()
        try:
            path = planner.plan(problem).waypoints
        except SarathiError:
            path = None
        outcome.add(time.perf_counter() - began, path)
    planner.shutdown()
    return outcome


def run_fcl_baseline(checker: CollisionChecker, pairs, time_limit_s: float) -> Outcome:
    """OMPL RRTConnect + python-fcl per state, as a user would wire it from OMPL's tutorials."""
    import ompl.base as ob
    import ompl.geometric as og

    reference = FclReference(checker)
    dof = checker.dof
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for i in range(dof):
        bounds.setLow(i, float(checker.lower_limits[i]))
        bounds.setHigh(i, float(checker.upper_limits[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)

    def valid(state) -> bool:
        return reference.is_valid(np.array([state[i] for i in range(dof)]))

    setup.setStateValidityChecker(valid)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    outcome = Outcome("fcl_baseline")
    for a, b in pairs:
        start, goal = space.allocState(), space.allocState()
        for i in range(dof):
            start[i], goal[i] = float(a[i]), float(b[i])
        setup.clear()
        began = time.perf_counter()
        setup.setStartAndGoalStates(start, goal)
        setup.solve(time_limit_s)
        path = None
        if setup.haveExactSolutionPath():
            # what is left of the problem's time: OMPL shortcuts and smooths until then or converged
            setup.simplifySolution(max(0.0, time_limit_s - (time.perf_counter() - began)))
            solution = setup.getSolutionPath()
            path = np.array([[solution.getState(k)[i] for i in range(dof)] for k in range(solution.getStateCount())])
        outcome.add(time.perf_counter() - began, path)
    return outcome


def run_pyroboplan(scene: Scene, checker: CollisionChecker, pairs, time_limit_s: float, seed: int) -> Outcome:
    inverse = np.linalg.inv(scene.robot_pose)
    obstacles = []
    for obstacle in scene.obstacles:
        if not obstacle.check_collision:
            continue
        for k, part in enumerate(obstacle.parts):
            entry = {
                "name": f"{obstacle.id}/{k}",
                "kind": part.shape.kind.value,
                "dimensions": list(part.shape.dimensions),
                "pose": (inverse @ part.pose).tolist(),
            }
            if part.shape.vertices is not None:
                entry |= {"vertices": part.shape.vertices.tolist(), "triangles": part.shape.triangles.tolist()}
            obstacles.append(entry)
    request = {
        "urdf": URDF,
        "joint_values": dict(zip(JOINT_NAMES, HOME_RAD)),
        "active_joints": list(ACTIVE_JOINTS),
        "obstacles": obstacles,
        "tested_pairs": [list(p) for p in checker.tested_solid_pairs],
        "problems": [{"start": a.tolist(), "goal": b.tolist()} for a, b in pairs],
        "time_limit_s": time_limit_s,
        "seed": seed,
    }
    with tempfile.TemporaryDirectory(prefix="sarathi-bench-") as folder:
        problem_file = pathlib.Path(folder) / "problem.json"
        problem_file.write_text(json.dumps(request))
        answer = pyroboplan_venv.run_peer(
            ROOT, problem_file, pathlib.Path(folder) / "result.json", timeout_s=60.0 + 3.0 * time_limit_s * len(pairs)
        )
    outcome = Outcome("pyroboplan")
    for result in answer["results"]:
        outcome.add(result["planning_time_s"], np.array(result["path"]) if result["solved"] else None)
    return outcome


# ---------------------------------------------------------------- scaling
def with_cubes(
    scene: Scene, count: int, seed: int, within_m: tuple[float, float], z_m: tuple[float, float], prefix: str = "cube"
) -> Scene:
    """`scene` plus `count` 3 cm cubes, uniform in angle, at a distance from the A1 axis in
    `within_m` and a height in `z_m` (m).

    Beyond the arm's reach (1.1-1.6 m) the problems stay as hard as they were, so what grows
    is the cost of more obstacles; in its workspace (0.25-0.9 m) they get harder as well.
    """
    rng = np.random.default_rng(seed)
    base = scene.robot_pose[:3, 3]
    added = []
    for k in range(count):
        angle, distance = rng.uniform(0.0, 2.0 * np.pi), rng.uniform(*within_m)
        pose = np.eye(4)
        pose[:3, 3] = base + [distance * np.cos(angle), distance * np.sin(angle), rng.uniform(*z_m)]
        added.append(Obstacle(f"{prefix}{k}", (Part(Shape.box(0.03, 0.03, 0.03), pose),)))
    return Scene(scene.obstacles + tuple(added), scene.robot_pose, scene.robot_file)


def with_mesh_cylinder(scene: Scene, triangles: int) -> tuple[Scene, int]:
    """`scene` with its cylinder replaced by a triangle mesh of the same cylinder (about `triangles` faces)."""
    import trimesh

    cylinder = next(o for o in scene.obstacles if o.id in ("cyl", "cylinder"))
    part = cylinder.parts[0]
    radius, height = part.shape.dimensions
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=max(8, triangles // 16))
    mesh = mesh.subdivide()  # 4 faces each: about `triangles`
    shape = Shape.mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces))
    kept = tuple(o for o in scene.obstacles if o is not cylinder)
    return Scene(kept + (Obstacle("cyl_mesh", (Part(shape, part.pose),)),), scene.robot_pose), len(mesh.faces)


def throughput(checker: CollisionChecker, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    states = rng.uniform(checker.lower_limits, checker.upper_limits, size=(200_000, checker.dof))
    checker.check_batch(states[:2048])  # warm up
    best_batch = min(_timed(lambda: checker.check_batch(states)) for _ in range(3))
    single = states[:5000]
    best_single = min(_timed(lambda: [checker.is_valid(q) for q in single]) for _ in range(3))
    return {"batch_configs_per_s": len(states) / best_batch, "single_state_us": best_single / len(single) * 1e6}


def _timed(run) -> float:
    began = time.perf_counter()
    run()
    return time.perf_counter() - began


# ---------------------------------------------------------------- report
def table(title: str, header: list[str], rows: list[list]) -> None:
    print(f"\n{title}")
    widths = [max(len(str(x)) for x in column) for column in zip(header, *rows)]
    for row in [header, ["-" * w for w in widths], *rows]:
        print("  ".join(str(x).rjust(w) for x, w in zip(row, widths)))


def plot(path: pathlib.Path, results: dict, scaling: list[tuple[int, float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    scenes = list(results)
    names = list(next(iter(results.values())))
    width = 0.8 / len(names)
    for k, name in enumerate(names):
        medians = [results[s][name]["median_ms"] for s in scenes]
        p95 = [results[s][name]["p95_ms"] for s in scenes]
        x = np.arange(len(scenes)) + k * width
        left.bar(x, medians, width, label=name)
        left.errorbar(
            x, medians, yerr=[np.zeros(len(scenes)), np.subtract(p95, medians)], fmt="none", ecolor="k", capsize=3
        )
    left.set_xticks(np.arange(len(scenes)) + width * (len(names) - 1) / 2, scenes)
    left.set_yscale("log")
    left.set_ylabel("ms, solve + simplify (median; line: p95)")
    left.set_title("100 blocked start/goal pairs per scene")
    left.legend()
    counts, medians = zip(*scaling)
    right.plot(counts, medians, "o-")
    right.set_xscale("log")
    right.set_yscale("log")
    right.set_xlabel("obstacles (appendix B + cubes out of reach)")
    right.set_ylabel("sarathi median, ms")
    right.set_title("cost of more obstacles")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pairs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--time-limit", type=float, default=1.0, help="per problem, s")
    parser.add_argument("--scenes", default=",".join(SCENES))
    parser.add_argument("--planner", default="rrt_connect", help="Sarathi planner plugin")
    parser.add_argument("--no-pyroboplan", action="store_true")
    parser.add_argument("--scaling-pairs", type=int, default=20)
    parser.add_argument("--plot", type=pathlib.Path, default=None, help="write a PNG of the results here")
    args = parser.parse_args()
    logging.getLogger("bench").setLevel(logging.WARNING)
    logging.getLogger("sarathi_planner").setLevel(logging.ERROR)  # "not checking base_link against table" each time

    figures: dict = {
        "pairs_per_scene": args.pairs,
        "time_limit_s": args.time_limit,
        "recheck_resolution_rad": RECHECK_RAD,
    }
    results: dict = {}
    for name in args.scenes.split(","):
        scene = load_scene(SCENES[name])
        checker = checker_for(scene)
        pairs, skipped = problems(checker, args.pairs, args.seed)
        outcomes = [
            run_sarathi(args.planner, checker, pairs, args.time_limit),
            run_fcl_baseline(checker, pairs, args.time_limit),
        ]
        if not args.no_pyroboplan:
            outcomes.append(run_pyroboplan(scene, checker, pairs, args.time_limit, args.seed))
        results[name] = {o.name: o.summary(checker, args.time_limit) for o in outcomes}
        rows = [
            [
                o,
                f"{r['success_rate']:.0%}",
                f"{r['median_ms']:.1f}",
                f"{r['p95_ms']:.1f}",
                f"{r['path_length_rad']:.2f}",
                f"{r['colliding_paths']}/{r['returned_paths']}",
            ]
            for o, r in results[name].items()
        ]
        table(
            f"{name}: {len(pairs)} blocked pairs ({skipped} trivially free pairs skipped, "
            f"{skipped / (skipped + len(pairs)):.0%})",
            ["planner", "solved", "median ms", "p95 ms", "length rad", "colliding (2 mrad re-check)"],
            rows,
        )
        ours = results[name][f"sarathi {args.planner}"]
        figures[f"{name}_success_rate"] = ours["success_rate"]
        figures[f"{name}_median_ms"] = ours["median_ms"]
        figures[f"{name}_p95_ms"] = ours["p95_ms"]
        figures[f"{name}_path_length_rad"] = ours["path_length_rad"]
        figures[f"{name}_colliding_paths"] = ours["colliding_paths"]
        figures[f"{name}_trivial_pairs_skipped"] = skipped
        for peer, r in results[name].items():
            if peer.startswith("sarathi"):
                continue
            figures[f"{name}_{peer}_median_ms"] = r["median_ms"]
            figures[f"{name}_{peer}_p95_ms"] = r["p95_ms"]
            figures[f"{name}_{peer}_success_rate"] = r["success_rate"]
            figures[f"{name}_{peer}_colliding_paths"] = r["colliding_paths"]
            figures[f"{name}_speedup_vs_{peer}"] = r["median_ms"] / ours["median_ms"]

    appendix = load_scene(SCENES["appendix_b"])
    figures |= throughput(checker_for(appendix), args.seed)
    table(
        "collision checks (appendix B)",
        ["batched configs/s", "single state µs"],
        [[f"{figures['batch_configs_per_s']:,.0f}", f"{figures['single_state_us']:.1f}"]],
    )

    scaling, rows = [], []
    for count in (0, 10, 100, 1000):
        scene = with_cubes(appendix, count, args.seed, (1.1, 1.6), (0.0, 1.2)) if count else appendix
        checker = checker_for(scene)
        pairs, _ = problems(checker, args.scaling_pairs, args.seed + 7)
        summary = run_sarathi(args.planner, checker, pairs, args.time_limit).summary(checker, args.time_limit)
        obstacles = len(scene.obstacles)
        scaling.append((obstacles, summary["median_ms"]))
        figures[f"obstacles_{obstacles}_median_ms"] = summary["median_ms"]
        figures[f"obstacles_{obstacles}_success_rate"] = summary["success_rate"]
        rows.append(
            [
                f"{obstacles} (out of reach)",
                f"{summary['success_rate']:.0%}",
                f"{summary['median_ms']:.1f}",
                f"{summary['p95_ms']:.1f}",
                summary["colliding_paths"],
            ]
        )
    for count in (10, 30, 100):
        scene = with_cubes(appendix, count, args.seed, (0.25, 0.9), (0.05, 1.2), "clutter")
        checker = checker_for(scene)
        pairs, _ = problems(checker, args.scaling_pairs, args.seed + 7)
        summary = run_sarathi(args.planner, checker, pairs, args.time_limit).summary(checker, args.time_limit)
        figures[f"clutter_{count}_median_ms"] = summary["median_ms"]
        figures[f"clutter_{count}_success_rate"] = summary["success_rate"]
        rows.append(
            [
                f"3 + {count} in the workspace",
                f"{summary['success_rate']:.0%}",
                f"{summary['median_ms']:.1f}",
                f"{summary['p95_ms']:.1f}",
                summary["colliding_paths"],
            ]
        )
    mesh_scene, faces = with_mesh_cylinder(appendix, 100_000)
    checker = checker_for(mesh_scene)
    pairs, _ = problems(checker, args.scaling_pairs, args.seed + 7)
    summary = run_sarathi(args.planner, checker, pairs, args.time_limit).summary(checker, args.time_limit)
    figures |= {
        "mesh_triangles": faces,
        "mesh_median_ms": summary["median_ms"],
        "mesh_success_rate": summary["success_rate"],
        "mesh_colliding_paths": summary["colliding_paths"],
    }
    rows.append(
        [
            f"cylinder as {faces:,} triangles",
            f"{summary['success_rate']:.0%}",
            f"{summary['median_ms']:.1f}",
            f"{summary['p95_ms']:.1f}",
            summary["colliding_paths"],
        ]
    )
    table(
        f"scaling, sarathi {args.planner} ({args.scaling_pairs} blocked pairs each)",
        ["obstacles", "solved", "median ms", "p95 ms", "colliding"],
        rows,
    )

    if args.plot:
        plot(args.plot, results, scaling)
        print(f"\nplot: {args.plot}")
    figures["targets"] = TARGETS
    print(json.dumps(figures, sort_keys=True))


if __name__ == "__main__":
    main()
