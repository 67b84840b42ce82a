"""Which pairs of geometry the collision checker tests, and why the others are left out.

The rule (`select_pairs`), for the robot's solids S and the obstacles' O:

1. *Constant pairs* are never tested per state: two solids whose relative pose no
   active joint changes (the same rigid group under the held passive joints — a
   finger and the palm — or two static ones — the base and an obstacle). They are
   tested once, when the checker is built. Apart, they can never collide (a proof,
   not a sample). In contact, they are left out and reported ("in contact in the
   held configuration": a closed finger on the palm, the base standing on the table).
2. *Adjacent links* are left out: links joined by one joint of the kinematic tree,
   where fixed joints join links into one body (so the palm, fixed to the flange
   link, is adjacent to the wrist link before it).
3. *Always in collision*: a self pair in collision in every one of ``samples``
   seeded random configurations of the active joints (within their limits) is a
   modelling overlap, left out and reported. Robot-obstacle pairs are never left
   out on sampling.
4. *Proven apart*: a self pair that never collided in the samples and whose
   relative pose depends on at most two active joints is swept over those joints'
   whole ranges by branch and bound: a box of joint values is free when the exact
   distance at its centre exceeds the pair's motion bound over the box
   (`RobotModel.pair_lever_arms` times the half widths). If every box is proven
   free (within a budget of distance queries) the pair can never collide and is
   left out; a collision found or the budget spent keeps it.
5. Every other pair is tested — including pairs that merely never collided in the
   samples. MoveIt's setup assistant drops "never in collision" pairs on sampling
   alone; a thousand samples are no proof that a pair cannot meet, so that
   heuristic is not used here.

Given an explicit list of disabled link pairs, rules 2 to 4 are replaced by the
list; rule 1 still holds (pieces of one rigid body — a link, or links joined by
fixed joints — are never paired, and constant pairs are tested once).
"""

from __future__ import annotations

import dataclasses
import logging
import warnings
from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError
from sarathi_planner.collision.geometry import RobotModel

logger = logging.getLogger(__name__)

ADJACENT = "adjacent links"
APART_CONSTANT = "fixed relative to each other, apart"
CONTACT_CONSTANT = "in contact in the held configuration, fixed relative to each other"
ALWAYS = "in collision in every sampled configuration"
PROVEN = "proven apart over the whole range of the joints between them"
USER = "disabled by the caller"
SAME_BODY = "one rigid body (a link, or links joined by fixed joints)"


@dataclasses.dataclass(frozen=True)
class DisabledPair:
    """A pair of solids that is not tested, with the reason."""

    first: str
    second: str
    reason: str


@dataclasses.dataclass(frozen=True)
class PairSelection:
    """The tested pairs (solid indices, robot solid first) and the left-out ones."""

    pairs: tuple[tuple[int, int], ...]
    disabled: tuple[DisabledPair, ...]


def exact_requests(data: pin.GeometryData, margin: float | np.ndarray = 0.0) -> None:
    """Make Pinocchio's collision requests exact, and set their security margins (m, one
    value or one per pair).

    Two defaults of Pinocchio 4.1's requests (with coal 3.0.3) miss collisions:

    * ``enable_cached_gjk_guess``: GJK warm-starts from the previous query; reusing
      one GeometryData then misses about 4 % of colliding random KR5 states (a 2 cm
      cylinder overlap found "free");
    * ``enable_contact = False`` (coal's own default is True): shallow overlaps are
      missed (an 11 um cylinder-cylinder penetration found "free").

    With both changed, Pinocchio agrees with coal called directly on every state tested.
    """
    margins = np.broadcast_to(np.asarray(margin, dtype=float), (len(data.collisionRequests),))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        for request, value in zip(data.collisionRequests, margins, strict=True):
            request.enable_cached_gjk_guess = False
            request.enable_contact = True
            request.security_margin = float(value)
        for request in data.distanceRequests:
            request.enable_cached_gjk_guess = False


def _collide(robot: RobotModel, i: int, j: int, q: np.ndarray) -> bool:
    """Exact test of one pair at full configuration q, with a fresh geometry data."""
    model, geometry = robot.model, robot.geometry_model
    probe = pin.GeometryModel()
    for k in (i, j):
        probe.addGeometryObject(geometry.geometryObjects[k])
    probe.addCollisionPair(pin.CollisionPair(0, 1))
    data = pin.GeometryData(probe)
    exact_requests(data)
    return bool(pin.computeCollisions(model, model.createData(), probe, data, q, False))


def select_pairs(
    robot: RobotModel,
    disabled_links: Iterable[tuple[str, str]] | None = None,
    samples: int = 1000,
    random_seed: int = 0,
    proof_budget: int = 3000,
) -> PairSelection:
    """Choose the tested pairs by the rule of this module's docstring.

    Args:
        robot: the robot and obstacles.
        disabled_links: link pairs never to test, or None for the default rule.
        samples: random configurations for the always-in-collision test.
        random_seed: seeds them.
        proof_budget: exact distance queries allowed per proof of rule 4.

    Raises:
        InvalidRequestError: a named link does not exist.
    """
    model, geometry = robot.model, robot.geometry_model
    solids = robot.solids
    robot_n = robot.robot_count
    body = [geometry.geometryObjects[s.geometry_index].parentJoint for s in solids[:robot_n]]
    parents = list(model.parents)

    user: set[frozenset[str]] | None = None
    if disabled_links is not None:
        links = {s.owner for s in solids[:robot_n]} | {f.name for f in model.frames if f.type == pin.FrameType.BODY}
        user = set()
        for first, second in disabled_links:
            unknown = [x for x in (first, second) if x not in links]
            if unknown:
                raise InvalidRequestError(
                    f"disabled collision pair ({first}, {second}) names unknown links {unknown}",
                    hint=f"links: {', '.join(sorted(links))}",
                    code=ErrorCode.INVALID_LINK_NAME,
                )
            user.add(frozenset((first, second)))

    disabled: list[DisabledPair] = []
    same_body: list[tuple[int, int]] = []
    constant: list[tuple[int, int]] = []
    candidates: list[tuple[int, int]] = []  # self pairs that move relative to each other
    obstacle_pairs: list[tuple[int, int]] = []
    for i in range(robot_n):
        for j in range(i + 1, len(solids)):
            a, b = solids[i], solids[j]
            if j >= robot_n:  # robot - obstacle
                (constant if a.group == 0 else obstacle_pairs).append((i, j))
                continue
            if body[i] == body[j]:  # one link, or links joined by fixed joints: one rigid body
                (constant if user is None else same_body).append((i, j))
                continue
            named = user is not None and frozenset((a.owner, b.owner)) in user
            if named:
                disabled.append(DisabledPair(a.name, b.name, USER))
                continue
            if a.group == b.group:
                constant.append((i, j))
                continue
            if user is None:
                bi, bj = body[i], body[j]
                if bi == bj or parents[bi] == bj or parents[bj] == bi:
                    disabled.append(DisabledPair(a.name, b.name, ADJACENT))
                    continue
            candidates.append((i, j))

    for i, j in same_body:
        disabled.append(DisabledPair(solids[i].name, solids[j].name, SAME_BODY))
    q_held = np.array(robot.q_held)
    for i, j in constant:
        a, b = solids[i], solids[j]
        if _collide(robot, i, j, q_held):
            disabled.append(DisabledPair(a.name, b.name, CONTACT_CONSTANT))
            log = logger.warning if j >= robot_n else logger.info
            log("not checking %s against %s: %s", a.name, b.name, CONTACT_CONSTANT)
        else:
            disabled.append(DisabledPair(a.name, b.name, APART_CONSTANT))

    if user is None and candidates and samples > 0:
        hits = _sample_hits(robot, candidates, samples, random_seed)
        kept = []
        for (i, j), count in zip(candidates, hits, strict=True):
            a, b = solids[i], solids[j]
            if count == samples + 1:
                disabled.append(DisabledPair(a.name, b.name, ALWAYS))
                logger.warning("not checking %s against %s: %s (%d samples)", a.name, b.name, ALWAYS, samples)
            elif count == 0 and _prove_apart(robot, i, j, proof_budget):
                disabled.append(DisabledPair(a.name, b.name, PROVEN))
            else:
                kept.append((i, j))
        candidates = kept

    return PairSelection(tuple(obstacle_pairs + candidates), tuple(disabled))


def _sample_hits(robot: RobotModel, candidates: list[tuple[int, int]], samples: int, random_seed: int) -> np.ndarray:
    """How often each pair collides in the held configuration and ``samples`` random ones."""
    model = robot.model
    probe = pin.GeometryModel()
    for obj in robot.geometry_model.geometryObjects:
        probe.addGeometryObject(obj)
    for i, j in candidates:
        probe.addCollisionPair(pin.CollisionPair(i, j))
    data = pin.GeometryData(probe)
    exact_requests(data)
    model_data = model.createData()
    rng = np.random.default_rng(random_seed)
    hits = np.zeros(len(candidates), dtype=int)
    q = np.array(robot.q_held)
    for k in range(samples + 1):
        if k:
            q[robot.active_q_indices] = rng.uniform(robot.lower_limits, robot.upper_limits)
        pin.computeCollisions(model, model_data, probe, data, q, False)
        hits += [result.isCollision() for result in data.collisionResults]
    return hits


def _prove_apart(robot: RobotModel, i: int, j: int, budget: int) -> bool:
    """True if solids i and j can never collide: branch and bound over the (at most two)
    active joints between them, with exact distances and the pair's motion bound."""
    arms = robot.pair_lever_arms(i, j)
    joints = np.flatnonzero(arms > 0.0)
    if len(joints) == 0 or len(joints) > 2:
        return False
    model = robot.model
    probe = pin.GeometryModel()
    for k in (i, j):
        probe.addGeometryObject(robot.geometry_model.geometryObjects[k])
    probe.addCollisionPair(pin.CollisionPair(0, 1))
    data = pin.GeometryData(probe)
    exact_requests(data)
    model_data = model.createData()
    q = np.array(robot.q_held)
    index = robot.active_q_indices[joints]
    cells = [(robot.lower_limits[joints], robot.upper_limits[joints])]
    spent = 0
    while cells:
        low, high = cells.pop()
        centre, half = (low + high) / 2.0, (high - low) / 2.0
        q[index] = centre
        pin.computeDistances(model, model_data, probe, data, q)
        distance = data.distanceResults[0].min_distance
        spent += 1
        if distance <= 1e-4 or spent > budget:
            return False  # a collision (or nearly), or too costly to prove
        reach = arms[joints] * half
        if distance > reach.sum() + 1e-6:
            continue
        k = int(np.argmax(reach))
        middle = centre[k]
        upper_low, lower_high = low.copy(), high.copy()
        upper_low[k], lower_high[k] = middle, middle
        cells.append((low, lower_high))
        cells.append((upper_low, high))
    return True
