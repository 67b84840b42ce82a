"""The path planner's collision checker: exact, fast, and certified along edges. Pure Python.

`CollisionChecker` tests a robot, described by its URDF, against a `Scene` and
against itself. The exact test is coal on the URDF's real collision geometry (via
Pinocchio) and the scene's primitives; the passive joints (the hand) are held at
the values given at construction and their links are checked like any other.
Which pairs are tested is decided once (`pairs.select_pairs`: adjacent links and
constant pairs left out, sampled overlaps reported, a few pairs proven apart).

Speed comes from three places:

* one state: Pinocchio's broad-phase manager (AABBs) in front of coal's narrow
  phase, with every buffer preallocated (`is_valid`, a few microseconds);
* many states: a numpy broad phase (`batch.BatchBounds`) that proves most
  configurations free or colliding with conservative bounds and leaves only the
  undecided ones to the exact test (`check_batch`);
* edges: certified conservative advancement (`motion_valid`), no fixed resolution.

Joint vectors ``q_active`` hold the active joints in the model's order (for the
KR5: a1..a6), rad (m for prismatic joints). Distances are metres.

One checker holds mutable buffers: use one instance per thread. A new scene or new
hand values need a new checker.
"""

from __future__ import annotations

import collections
import ctypes
import dataclasses
import logging
import math
import os
import time
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError
from sarathi_planner.collision import batch as batch_module
from sarathi_planner.collision.geometry import RobotModel
from sarathi_planner.collision.pairs import DisabledPair, exact_requests, select_pairs
from sarathi_planner.scene.model import Scene

logger = logging.getLogger(__name__)

_INF = math.inf
#: what coal's margin tests are trusted to, m (its GJK tolerance is 1e-6)
_COAL_TOLERANCE_M = 2e-6


def _van_der_corput(count: int) -> tuple[float, ...]:
    """0.5, 0.25, 0.75, 0.125, ...: each prefix spreads evenly over (0, 1)."""
    out = []
    for k in range(1, count + 1):
        value, denominator = 0.0, 1.0
        while k:
            denominator *= 2.0
            k, bit = divmod(k, 2)
            value += bit / denominator
        out.append(value)
    return tuple(out)


_SCREEN_MAX = 32
_SCREEN_ORDER = _van_der_corput(_SCREEN_MAX)
#: certified edges a checker remembers
_CERTIFIED_KEPT = 4096


@dataclasses.dataclass(frozen=True)
class CheckerOptions:
    """Tunables of a `CollisionChecker`.

    Attributes:
        samples: random configurations for the always-in-collision pair rule.
        random_seed: seeds them.
        proof_budget: exact distance queries per pair for the proven-apart rule.
        coarsest_margin_m: largest clearance asked of an edge state, m.
        start_margin_m: clearance asked of an edge's first state, m.
        finest_margin_m: an edge whose states cannot be given this clearance is
            rejected (it may touch an obstacle within this distance), m.
        screen_step_rad: an edge is screened at one state per this much motion of its
            longest-moving joint (at most 32) before it is certified, rad.
        weight_floor: smallest margin weight of a slow pair (see `motion_valid`).
        batch_block: configurations per numpy block in `check_batch`.
        keep_heap: let glibc keep freed memory for reuse (`keep_heap`), process-wide.
    """

    samples: int = 1000
    random_seed: int = 0
    proof_budget: int = 3000
    coarsest_margin_m: float = 0.32
    start_margin_m: float = 0.04
    finest_margin_m: float = 1e-4
    screen_step_rad: float = 0.1
    weight_floor: float = 0.1
    batch_block: int = 2048
    keep_heap: bool = False


@dataclasses.dataclass
class CheckCounters:
    """Work done since construction or the last `reset`.

    Attributes:
        states: exact single-state tests (`is_valid`, the undecided ones of
            `check_batch`), each one broad-phase + narrow-phase query.
        batch_configs: configurations given to `check_batch`.
        batch_exact: of those, how many needed the exact test.
        edges: `motion_valid` calls.
        edge_checks: state tests spent on edges (with or without a margin).
        screens: `motion_screen` calls.
        distances: `distance` calls.
        certify_states: states re-checked by `certify`.
    """

    states: int = 0
    batch_configs: int = 0
    batch_exact: int = 0
    edges: int = 0
    screens: int = 0
    edge_checks: int = 0
    distances: int = 0
    certify_states: int = 0

    def reset(self) -> None:
        for field in dataclasses.fields(self):
            setattr(self, field.name, 0)

    def as_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Certificate:
    """Result of `CollisionChecker.certify`.

    Attributes:
        ok: no state checked is in collision.
        states_checked: states tested.
        resolution_rad: largest joint step between consecutive tested states, rad.
        segment: index of the first segment with a colliding state (None if ok).
        fraction: where on that segment, 0..1.
        q_active: the colliding state.
        contacts: which pairs touch there (link, link or obstacle id).
    """

    ok: bool
    states_checked: int
    resolution_rad: float
    segment: int | None = None
    fraction: float | None = None
    q_active: np.ndarray | None = None
    contacts: tuple[tuple[str, str], ...] = ()


def keep_heap() -> bool:
    """Ask glibc to keep freed memory instead of returning it to the system.

    numpy's temporaries in `check_batch` are large enough that glibc hands them back
    after every block (mmap, heap trimming), so the next block faults the pages in
    again: up to 40 % of the batch time, depending on the process's allocation
    history. Raising M_TRIM_THRESHOLD and M_MMAP_THRESHOLD (to 256 and 32 MB) keeps
    them. The setting is process-wide; the process keeps its peak heap (tens of MB).
    Returns False where there is no glibc ``mallopt``.
    """
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    return bool(mallopt(m_trim_threshold, 256 << 20)) and bool(mallopt(m_mmap_threshold, 32 << 20))


class CollisionChecker:
    """Collision checking of one robot (passive joints held) in one scene.

    Args:
        urdf: URDF file path or text.
        base_pose: 4x4 transform robot base -> world; None: ``scene.robot_pose``.
        scene: the obstacles (those with ``check_collision`` only), world frame.
        q_held: every joint of the model (Pinocchio's q: non-mimic joints in model
            order), shape (nq,); the passive joints keep these values.
        active_joints: the joints that move (any order; kept in model order).
        disabled_pairs: link pairs never to test; None: the default rule
            (`pairs` module).
        options: tunables; None: the defaults.

    Raises:
        InvalidRequestError: a bad URDF, joint names, joint values, pose or scene.
    """

    def __init__(
        self,
        urdf: str | os.PathLike[str],
        base_pose: np.ndarray | None,
        scene: Scene,
        q_held: Sequence[float] | np.ndarray,
        active_joints: Sequence[str],
        disabled_pairs: Sequence[tuple[str, str]] | None = None,
        options: CheckerOptions | None = None,
    ) -> None:
        began = time.perf_counter()
        self.options = options or CheckerOptions()
        if not (0.0 < self.options.finest_margin_m <= self.options.coarsest_margin_m):
            raise InvalidRequestError(
                "edge margins must satisfy 0 < finest_margin_m <= coarsest_margin_m",
                hint="e.g. 1e-4 and 0.04 m",
                code=ErrorCode.INVALID_PARAMETER,
            )
        pose = scene.robot_pose if base_pose is None else base_pose
        robot = RobotModel(urdf, active_joints, np.asarray(q_held, dtype=float), pose, scene)
        self._robot = robot
        selection = select_pairs(
            robot, disabled_pairs, self.options.samples, self.options.random_seed, self.options.proof_budget
        )
        self._pairs = selection.pairs
        #: the pairs left out, with the reason
        self.disabled_pairs: tuple[DisabledPair, ...] = selection.disabled

        model, geometry = robot.model, robot.geometry_model
        for i, j in self._pairs:
            geometry.addCollisionPair(pin.CollisionPair(robot.solids[i].geometry_index, robot.solids[j].geometry_index))
        self._model = model
        self._geometry = geometry
        self._data = model.createData()
        self._gdata = pin.GeometryData(geometry)
        exact_requests(self._gdata)
        self._manager = pin.BroadPhaseManager_NaiveCollisionManager(model, geometry, self._gdata)
        self._compute = pin.computeCollisions

        #: per tested pair, bound of the relative speed of its solids per unit joint speed, (pairs, dof), m/rad
        self.pair_speed = np.array([robot.pair_lever_arms(i, j) for i, j in self._pairs]).reshape(-1, robot.dof)
        # edges: one broad-phase manager per clearance level; a pair's margin is the
        # level's margin times its weight, its typical speed relative to the fastest pair's
        typical = self.pair_speed.sum(axis=1)
        self._weights = np.clip(typical / max(float(typical.max(initial=0.0)), 1e-12), self.options.weight_floor, 1.0)
        margins = []
        margin = self.options.coarsest_margin_m
        while margin >= self.options.finest_margin_m * (1.0 - 1e-12):
            margins.append(margin)
            margin /= 2.0
        self._margins = np.array(margins)
        # coal's distances are good to about 1e-6 m: a state cleared by margin m w_p is
        # trusted for m w_p - 2e-6 only (the smallest weighted margin decides)
        smallest = self._margins * float(self._weights.min(initial=1.0))
        self._reach_factor = np.clip(1.0 - _COAL_TOLERANCE_M / smallest, 0.5, 1.0 - 1e-9)
        self._start_level = int(np.argmin(np.abs(self._margins - self.options.start_margin_m)))
        self._level_data = []
        self._level_managers = []
        for margin in margins:
            data = pin.GeometryData(geometry)
            exact_requests(data, margin * self._weights)
            self._level_data.append(data)
            self._level_managers.append(pin.BroadPhaseManager_NaiveCollisionManager(model, geometry, data))

        self._batch = batch_module.BatchBounds(robot, list(self._pairs))
        if self.options.keep_heap:
            keep_heap()
        self._q = np.array(robot.q_held)
        # the active joints' place in q: a slice where they are contiguous (a view, faster), else their indices
        self._index: slice | np.ndarray = slice(robot.active_q_indices[0], robot.active_q_indices[-1] + 1)
        if list(robot.active_q_indices) != list(range(self._index.start, self._index.stop)):
            self._index = robot.active_q_indices
        self._names = [(robot.solids[i].owner, robot.solids[j].owner) for i, j in self._pairs]
        self._dof = robot.dof
        self.counters = CheckCounters()
        # edges certified free, both ways, newest last: this checker's scene, robot and held joints
        # never change (a change builds a new checker), so an edge asked again is answered at once
        self._certified: collections.OrderedDict[bytes, None] = collections.OrderedDict()
        logger.info(
            "collision checker: %d pairs tested, %d left out, built in %.0f ms",
            len(self._pairs), len(self.disabled_pairs), (time.perf_counter() - began) * 1e3,
        )  # fmt: skip

    # ------------------------------------------------------------------ properties

    @property
    def active_joints(self) -> tuple[str, ...]:
        return self._robot.active_joints

    @property
    def dof(self) -> int:
        return self._robot.dof

    @property
    def lower_limits(self) -> np.ndarray:
        return self._robot.lower_limits.copy()

    @property
    def upper_limits(self) -> np.ndarray:
        return self._robot.upper_limits.copy()

    @property
    def tested_pairs(self) -> tuple[tuple[str, str], ...]:
        """The pairs tested, as (robot link, link or obstacle id)."""
        return tuple(self._names)

    @property
    def tested_solid_pairs(self) -> tuple[tuple[str, str], ...]:
        """The pairs tested, as geometry object names."""
        solids = self._robot.solids
        return tuple((solids[i].name, solids[j].name) for i, j in self._pairs)

    @property
    def robot(self) -> RobotModel:
        """The geometry (for tests and tools)."""
        return self._robot

    def full_configuration(self, q_active: object) -> np.ndarray:
        """Every joint's value (Pinocchio's q): the active ones from ``q_active``, the rest held."""
        q = np.array(self._robot.q_held)
        q[self._index] = self._active(q_active)
        return q

    def _active(self, q_active: object) -> np.ndarray:
        try:
            arr = np.asarray(q_active, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidRequestError(
                f"joint values are not numbers: {exc}",
                hint=f"one value per active joint: {', '.join(self.active_joints)}",
                code=ErrorCode.INVALID_JOINT_VALUES,
            ) from exc
        if arr.shape != (self.dof,) or not np.isfinite(arr).all():
            raise InvalidRequestError(
                f"joint values of shape {arr.shape} (finite: {bool(np.isfinite(arr).all())}), "
                f"expected ({self.dof},) finite",
                hint=f"one value per active joint: {', '.join(self.active_joints)}",
                code=ErrorCode.INVALID_JOINT_VALUES,
            )
        return arr

    # ------------------------------------------------------------------ one state

    def is_valid(self, q_active: Sequence[float] | np.ndarray) -> bool:
        """True if the robot at ``q_active`` (shape (dof,), rad) touches nothing (exact test).

        Joint limits are not tested here.
        """
        q = self._q
        try:
            if len(q_active) != self._dof:
                raise ValueError
            q[self._index] = q_active
        except (TypeError, ValueError):
            self._active(q_active)  # raises the error that says what is wrong
            raise
        if not q.dot(q) < _INF:  # NaN or infinite values
            self._active(q_active)
        self.counters.states += 1
        return not self._compute(self._model, self._data, self._manager, q, True)

    def collisions(self, q_active: Sequence[float] | np.ndarray) -> list[tuple[str, str]]:
        """Every tested pair in contact at ``q_active``: (robot link, link or obstacle id), each once."""
        q = self.full_configuration(q_active)
        pin.computeCollisions(self._model, self._data, self._geometry, self._gdata, q, False)
        found: list[tuple[str, str]] = []
        for name, result in zip(self._names, self._gdata.collisionResults):
            if result.isCollision() and name not in found:
                found.append(name)
        return found

    def distance(self, q_active: Sequence[float] | np.ndarray) -> float:
        """Smallest distance between tested pairs at ``q_active``, m; 0 or negative
        (penetration depth, for primitives) when in collision."""
        q = self.full_configuration(q_active)
        self.counters.distances += 1
        if not self._pairs:
            return _INF
        nearest = pin.computeDistances(self._model, self._data, self._geometry, self._gdata, q)
        return float(self._gdata.distanceResults[nearest].min_distance)

    def distances(self, q_active: Sequence[float] | np.ndarray) -> dict[tuple[str, str], float]:
        """The distance of every tested pair (solid names), m."""
        q = self.full_configuration(q_active)
        pin.computeDistances(self._model, self._data, self._geometry, self._gdata, q)
        return {
            names: float(result.min_distance)
            for names, result in zip(self.tested_solid_pairs, self._gdata.distanceResults)
        }

    # ------------------------------------------------------------------ many states

    def check_batch(self, q_active: np.ndarray) -> np.ndarray:
        """Validity of many configurations, shape (N, dof) rad -> (N,) bool (True: free).

        The numpy broad phase decides most configurations; the rest get the exact
        test. The result equals `is_valid` for every configuration: the broad phase
        only answers where its bounds prove the answer.
        """
        q = np.asarray(q_active, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.dof or not np.isfinite(q).all():
            raise InvalidRequestError(
                f"configurations of shape {q.shape}, expected (N, {self.dof}) finite values",
                hint=f"one row per configuration, columns {', '.join(self.active_joints)}",
                code=ErrorCode.INVALID_JOINT_VALUES,
            )
        valid = np.empty(len(q), dtype=bool)
        block = self.options.batch_block
        exact = 0
        full = self._q
        compute, model, data, manager, index = self._compute, self._model, self._data, self._manager, self._index
        for start in range(0, len(q), block):
            chunk = q[start : start + block]
            codes = self._batch.classify(chunk)
            valid[start : start + len(chunk)] = codes == batch_module.FREE
            for k in np.flatnonzero(codes == batch_module.UNKNOWN):
                full[index] = chunk[k]
                valid[start + k] = not compute(model, data, manager, full, True)
                exact += 1
        self.counters.batch_configs += len(q)
        self.counters.batch_exact += exact
        self.counters.states += exact
        return valid

    # ------------------------------------------------------------------ edges

    def motion_screen(
        self, q_a: Sequence[float] | np.ndarray, q_b: Sequence[float] | np.ndarray, step_rad: float | None = None
    ) -> bool:
        """False if the segment is surely blocked; True means only *probably* free.

        The end states and one state per ``step_rad`` (default the options'
        ``screen_step_rad``) of the longest joint motion, midpoint first, exactly. Not a
        certificate: a lazy planner grows its trees with this and certifies the edges
        of the path it returns with `motion_valid`.
        """
        a = self._active(q_a)
        b = self._active(q_b)
        full, index = self._q, self._index
        compute, model, data, manager = self._compute, self._model, self._data, self._manager
        step = b - a
        count = max(1, math.ceil(float(np.max(np.abs(step))) / (step_rad or self.options.screen_step_rad)))
        fractions = (1.0, 0.0) + (
            _SCREEN_ORDER[:count] if count <= _SCREEN_MAX else tuple((np.arange(1, count) / count).tolist())
        )
        self.counters.screens += 1
        for fraction in fractions:
            full[index] = a + fraction * step
            self.counters.edge_checks += 1
            if compute(model, data, manager, full, True):
                return False
        return True

    def motion_valid(self, q_a: Sequence[float] | np.ndarray, q_b: Sequence[float] | np.ndarray) -> bool:
        """True if the straight joint-space segment from ``q_a`` to ``q_b`` is free, certified.

        Conservative advancement. Along the segment q(t) = q_a + t (q_b - q_a),
        t in [0, 1], no point of a tested pair's solid moves relative to the other
        solid by more than ``pair_speed[p] @ abs(q_b - q_a)`` per unit t: the speed
        of a point p is at most sum_i |dq_i| dist(p, axis_i) (revolute) or |dq_i|
        (prismatic), and `RobotModel.lever_arms` bounds dist(p, axis_i) over every
        configuration — for the joint's own link from the shape's hull, further down
        the chain by the triangle inequality over the joint offsets and the solid's
        bounding sphere; joints that move both solids of a pair do not count.

        So if a state q(t) keeps a clearance of at least m w_p from every pair p (one
        broad-phase + narrow-phase query with per-pair security margins; w_p in
        (0, 1] weighs slow pairs down), the whole interval |t' - t| < m / max_p
        (speed_p / w_p) is free. The segment is covered by such intervals from t = 0
        on: each state passing its margin test certifies its interval and the next
        state asks for twice the margin (a step twice as long); a state failing it
        is tested exactly — a collision ends the check (False) — and asked again,
        nearer, with half the margin. An edge that would need less than the finest
        margin is rejected (False: it passes within ``finest_margin_m`` of
        something). The end states and the midpoint are tested exactly first. No
        fixed resolution: the step follows the clearance. A margin test is trusted
        for 2e-6 m less than its margin (coal's tolerance).
        """
        a = self._active(q_a)
        b = self._active(q_b)
        self.counters.edges += 1
        key = a.tobytes() + b.tobytes()
        if key in self._certified:  # certified before (e.g. a motion controller's re-check)
            self._certified.move_to_end(key)
            return True
        if self._certify_edge(a, b):
            for edge in (key, b.tobytes() + a.tobytes()):
                self._certified[edge] = None
            while len(self._certified) > _CERTIFIED_KEPT:
                self._certified.popitem(last=False)
            return True
        return False

    def _certify_edge(self, a: np.ndarray, b: np.ndarray) -> bool:
        """`motion_valid`'s check of the edge a-b (active joints), without the cache."""
        counters = self.counters
        full = self._q
        index = self._index
        compute, model, data = self._compute, self._model, self._data
        # the end states, exactly
        for end in (b, a):
            full[index] = end
            counters.edge_checks += 1
            if compute(model, data, self._manager, full, True):
                return False
        step = b - a
        if len(self._pairs) == 0 or not step.any():
            return True
        # a coarse screen first — the midpoint, then quarter points and so on, one state per
        # `screen_step_rad` of the longest joint motion: most colliding edges are rejected
        # here for a few exact tests, before the certifying sweep
        count = min(_SCREEN_MAX, max(1, math.ceil(float(np.max(np.abs(step))) / self.options.screen_step_rad)))
        for fraction in _SCREEN_ORDER[:count]:
            full[index] = a + fraction * step
            counters.edge_checks += 1
            if compute(model, data, self._manager, full, True):
                return False
        # margins of level l are margins[l] * weight[p]: reach = margins[l] / speed
        speed = float(np.max(self.pair_speed @ np.abs(step) / self._weights))  # m per unit t
        margins, managers, factors = self._margins, self._level_managers, self._reach_factor
        last = len(managers) - 1
        level = self._start_level
        t = 0.0  # [0, t] is certified
        while t < 1.0:
            reach = margins[level] / speed * factors[level]
            s = t + reach if t + reach < 1.0 else 1.0
            full[index] = a + s * step
            counters.edge_checks += 1
            if not compute(model, data, managers[level], full, True):
                t = s + reach  # clear by the margin: [s - reach, s + reach] is free
                if level > 0:
                    level -= 1  # try a coarser margin next
                continue
            counters.edge_checks += 1
            if compute(model, data, self._manager, full, True):
                return False  # in collision
            if level == last:
                return False  # closer than the finest margin: not certified
            level += 1
        return True

    def path_valid(self, waypoints: Sequence[Sequence[float]] | np.ndarray) -> bool:
        """True if every segment between consecutive waypoints (shape (K, dof)) is certified free."""
        points = np.asarray(waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != self.dof or len(points) == 0:
            raise InvalidRequestError(
                f"waypoints of shape {points.shape}, expected (K, {self.dof}) with K >= 1",
                code=ErrorCode.INVALID_JOINT_VALUES,
            )
        if len(points) == 1:
            return self.is_valid(self._active(points[0]))
        return all(self.motion_valid(points[k], points[k + 1]) for k in range(len(points) - 1))

    # ------------------------------------------------------------------ independent re-check

    def certify(self, waypoints: Sequence[Sequence[float]] | np.ndarray, resolution: float = 1e-3) -> Certificate:
        """Re-check a path state by state at a fine joint resolution, exactly and
        independently of the broad phases and of `motion_valid`'s bound.

        Each segment is sampled so that no joint moves more than ``resolution``
        (rad) between consecutive samples, ends included; each sample gets the
        plain pairwise exact test (every tested pair through coal, no broad phase).
        A discrete re-check, for tests and benchmarks: it can miss an obstacle
        thinner than the motion between two samples.
        """
        points = np.asarray(waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != self.dof or len(points) == 0 or not resolution > 0.0:
            raise InvalidRequestError(
                f"waypoints of shape {points.shape} and resolution {resolution}",
                hint=f"(K, {self.dof}) waypoints, resolution > 0 rad",
                code=ErrorCode.INVALID_JOINT_VALUES,
            )
        data = pin.GeometryData(self._geometry)
        exact_requests(data)
        model_data = self._model.createData()
        q = np.array(self._robot.q_held)
        checked = 0
        segments = max(1, len(points) - 1)
        for s in range(segments):
            start = points[s]
            end = points[min(s + 1, len(points) - 1)]
            count = max(1, math.ceil(float(np.max(np.abs(end - start))) / resolution - 1e-9))
            for k in range(0 if s == 0 else 1, count + 1):
                fraction = k / count
                qa = start + fraction * (end - start)
                q[self._index] = qa
                checked += 1
                if pin.computeCollisions(self._model, model_data, self._geometry, data, q, False):
                    contacts = tuple(
                        dict.fromkeys(n for n, r in zip(self._names, data.collisionResults) if r.isCollision())
                    )
                    self.counters.certify_states += checked
                    return Certificate(False, checked, resolution, s, fraction, qa, contacts)
        self.counters.certify_states += checked
        return Certificate(True, checked, resolution)
