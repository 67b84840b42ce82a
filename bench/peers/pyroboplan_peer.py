"""The pyroboplan peer: pyroboplan 1.3.1's RRT-Connect + ``shortcut_path``, as shipped,
on the problems of a benchmark JSON file. Runs inside the peer venv (`pyroboplan_venv`):

    python pyroboplan_peer.py PROBLEM.json RESULT.json

Set up as pyroboplan's examples set up a robot: a Pinocchio model and collision model
from the URDF, obstacles added as coal shapes fixed to the universe, the collision pairs
set by hand. The passive joints are locked at their values (``buildReducedModel``), so
the planner samples only the active joints; a mimic joint takes its leader's value
times its multiplier plus its offset. Planner: ``RRTPlannerOptions(rrt_connect=True,
bidirectional_rrt=True, max_planning_time=time_limit_s, rng_seed=seed)``, every other
option pyroboplan's default; then ``shortcut_path`` with its defaults.

Known behaviour of 1.3.1, kept as shipped: ``shortcut_path`` checks the segment between
its two sampled points but splices the path so that the first of them is dropped, so the
segment it keeps was never checked and its paths can pass through obstacles (the RRT
paths themselves are free at pyroboplan's 0.05 rad resolution). Validate the paths.

Problem JSON: ``urdf`` (text, primitive or no collision meshes), ``joint_values``
(name -> rad, every non-mimic joint), ``active_joints`` (names), ``obstacles`` (name,
kind box|cylinder|sphere|mesh, dimensions: box full x y z, cylinder radius and full
height along local z, sphere radius, metres; vertices and triangles for a mesh; pose:
4x4 shape frame -> URDF root link frame), ``tested_pairs`` (geometry object names as
``buildGeomFromUrdf`` names them, and obstacle names), ``problems`` (start, goal:
active joint values in ``active_joints`` order, rad), ``time_limit_s``, ``seed``.

Result JSON: ``pyroboplan_version``, ``pinocchio_version`` and ``results``, one per
problem: ``solved``, ``planning_time_s`` (``plan`` + ``shortcut_path`` only),
``path`` (active joint values, start first and goal last, rad; [] if unsolved) and
``error`` ("" if solved). A problem's error is reported in its result; a bad model or
scene stops the run with a message on stderr and exit code 1.
"""

from __future__ import annotations

import contextlib
import json
import random
import sys
import time
import traceback
import xml.etree.ElementTree as ET
from importlib.metadata import version
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from pyroboplan.core.utils import check_collisions_at_state
from pyroboplan.planning.path_shortcutting import shortcut_path
from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions

#: how close a returned path's ends must be to the start and goal, rad
ENDPOINT_TOLERANCE_RAD = 1e-9


class PeerSetupError(Exception):
    """The problem file describes a model or scene this peer cannot build."""


def mimic_values(urdf: str, joint_values: dict[str, float]) -> dict[str, float]:
    """The value of every mimic joint of ``urdf`` not in ``joint_values``, from its leader (rad)."""
    values = {}
    for joint in ET.fromstring(urdf).iter("joint"):
        mimic = joint.find("mimic")
        name = joint.get("name")
        if mimic is None or name in joint_values:
            continue
        leader = mimic.get("joint")
        if leader not in joint_values:
            raise PeerSetupError(f"mimic joint {name} follows {leader}, which has no value in joint_values")
        multiplier = float(mimic.get("multiplier", 1.0))
        offset = float(mimic.get("offset", 0.0))
        values[name] = multiplier * float(joint_values[leader]) + offset
    return values


def reference_configuration(model: pin.Model, joint_values: dict[str, float]) -> np.ndarray:
    """Pinocchio's q for ``model`` with every joint at its value in ``joint_values``."""
    q = pin.neutral(model)
    for joint_id in range(1, model.njoints):
        name = model.names[joint_id]
        if name not in joint_values:
            raise PeerSetupError(f"joint {name} of the URDF has no value in joint_values")
        value = float(joint_values[name])
        joint = model.joints[joint_id]
        if joint.nq == 1:
            q[joint.idx_q] = value
        elif joint.nq == 2:  # continuous joint: (cos, sin)
            q[joint.idx_q : joint.idx_q + 2] = np.cos(value), np.sin(value)
        else:
            raise PeerSetupError(f"joint {name} has {joint.nq} position variables; only 1-DOF joints are supported")
    return q


def obstacle_shape(obstacle: dict) -> coal.CollisionGeometry:
    """The coal shape of one obstacle of the problem file."""
    kind, dims = obstacle["kind"], [float(d) for d in obstacle.get("dimensions", [])]
    if kind == "box":
        return coal.Box(dims[0], dims[1], dims[2])
    if kind == "cylinder":
        return coal.Cylinder(dims[0], dims[1])
    if kind == "sphere":
        return coal.Sphere(dims[0])
    if kind == "mesh":
        vertices = np.asarray(obstacle["vertices"], dtype=float)
        triangles = np.asarray(obstacle["triangles"], dtype=np.int64)
        mesh = coal.BVHModelOBBRSS()
        mesh.beginModel(len(triangles), len(vertices))
        mesh.addVertices(vertices)
        mesh.addTriangles(triangles)
        mesh.endModel()
        return mesh
    raise PeerSetupError(f"obstacle {obstacle['name']}: unknown kind {kind!r}")


def build_models(problem: dict) -> tuple[pin.Model, pin.GeometryModel, list[int]]:
    """The reduced model (active joints only), its collision model with the obstacles and
    exactly the tested pairs, and for each reduced-model joint its index in ``active_joints``."""
    urdf = problem["urdf"]
    active = list(problem["active_joints"])
    joint_values = dict(problem["joint_values"])
    joint_values.update(mimic_values(urdf, joint_values))

    full_model = pin.buildModelFromXML(urdf)
    full_geometry = pin.buildGeomFromUrdfString(full_model, urdf, pin.GeometryType.COLLISION)
    unknown = sorted(set(active) - set(full_model.names))
    if unknown:
        raise PeerSetupError(f"active joints not in the URDF: {unknown}")
    locked = [j for j in range(1, full_model.njoints) if full_model.names[j] not in active]
    model, collision_model = pin.buildReducedModel(
        full_model, full_geometry, locked, reference_configuration(full_model, joint_values)
    )
    if model.nq != len(active):
        raise PeerSetupError(f"reduced model has nq = {model.nq} for {len(active)} active joints")
    order = [active.index(model.names[j]) for j in range(1, model.njoints)]

    for obstacle in problem["obstacles"]:
        pose = np.asarray(obstacle["pose"], dtype=float)
        placement = pin.SE3(pose[:3, :3], pose[:3, 3])
        collision_model.addGeometryObject(pin.GeometryObject(obstacle["name"], 0, placement, obstacle_shape(obstacle)))

    collision_model.removeAllCollisionPairs()
    for first, second in problem["tested_pairs"]:
        ids = []
        for name in (first, second):
            if not collision_model.existGeometryName(name):
                raise PeerSetupError(f"tested pair ({first}, {second}): no geometry object named {name}")
            ids.append(collision_model.getGeometryId(name))
        collision_model.addCollisionPair(pin.CollisionPair(ids[0], ids[1]))
    return model, collision_model, order


def plan_one(planner: RRTPlanner, model, collision_model, q_start, q_goal) -> tuple[list, float, str]:
    """(path in model order or [], planning time in s, error text) of one problem."""
    began = time.perf_counter()
    path = planner.plan(q_start, q_goal)
    if path:
        path = shortcut_path(model, collision_model, path)
    elapsed = time.perf_counter() - began
    if path is None:
        if check_collisions_at_state(model, collision_model, q_start):
            return [], elapsed, "start configuration in collision"
        return [], elapsed, "goal configuration in collision"
    if not path:
        return [], elapsed, f"no path found in {planner.options.max_planning_time:g} s"
    if (
        np.abs(np.asarray(path[0]) - q_start).max() > ENDPOINT_TOLERANCE_RAD
        or np.abs(np.asarray(path[-1]) - q_goal).max() > ENDPOINT_TOLERANCE_RAD
    ):
        return [], elapsed, "returned path does not run from the start to the goal"
    return path, elapsed, ""


def run(problem: dict) -> dict:
    """Plan every problem of ``problem``; the result JSON object."""
    seed = int(problem["seed"])
    random.seed(seed)
    np.random.seed(seed)
    model, collision_model, order = build_models(problem)
    options = RRTPlannerOptions(
        rrt_connect=True,
        bidirectional_rrt=True,
        max_planning_time=float(problem["time_limit_s"]),
        rng_seed=seed,  # plan() reseeds numpy from this each call (None: from the OS)
    )
    planner = RRTPlanner(model, collision_model, options=options)

    results = []
    for index, item in enumerate(problem["problems"]):
        try:
            start = np.asarray(item["start"], dtype=float)
            goal = np.asarray(item["goal"], dtype=float)
            if start.shape != (len(order),) or goal.shape != (len(order),):
                raise ValueError(f"start and goal need {len(order)} values, got {start.shape} and {goal.shape}")
            path, elapsed, error = plan_one(planner, model, collision_model, start[order], goal[order])
            active_path = []
            for q in path:
                q_active = np.empty(len(order))
                q_active[order] = q
                active_path.append(q_active.tolist())
            results.append(dict(solved=not error, planning_time_s=elapsed, path=active_path, error=error))
        except Exception as exc:  # a problem's failure is its result, never the run's
            print(f"problem {index}: {traceback.format_exc()}", file=sys.stderr)
            results.append(dict(solved=False, planning_time_s=0.0, path=[], error=f"{type(exc).__name__}: {exc}"))
    return dict(pyroboplan_version=version("pyroboplan"), pinocchio_version=pin.__version__, results=results)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: pyroboplan_peer.py PROBLEM.json RESULT.json", file=sys.stderr)
        return 2
    problem = json.loads(Path(args[0]).read_text())
    # pyroboplan prints its progress; keep stdout clean and the chatter with the logs
    with contextlib.redirect_stdout(sys.stderr):
        try:
            result = run(problem)
        except PeerSetupError as exc:
            print(f"pyroboplan peer: {exc}", file=sys.stderr)
            return 1
    Path(args[1]).write_text(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
