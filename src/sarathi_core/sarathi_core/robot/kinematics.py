"""Forward and inverse kinematics of a URDF robot, on Pinocchio. Pure Python, no ROS.

Joint vectors ``q`` hold every non-mimic joint of the URDF in the model's order
(for the KUKA + SDH: a1..a6, then the seven hand joints), shape (n,), rad (m for
prismatic joints). A mimic joint follows its leader: the model is built with
Pinocchio's ``mimic=True``, where a mimic joint has no coordinate of its own.
Poses are 4x4 homogeneous transforms of a link in the model's root frame, metres.

Inverse kinematics move the *active* joints only (default: all of them); the
passive ones (a hand) stay at the seed's values. A `Kinematics` holds one Pinocchio
data buffer: use one instance per thread.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import pathlib
import time
from collections.abc import Iterator, Sequence

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _posv

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError, SarathiError

logger = logging.getLogger(__name__)

_TWO_PI = 2.0 * math.pi


class UnknownLinkError(InvalidRequestError):
    """A link or frame name the model does not have."""

    default_code = ErrorCode.INVALID_LINK_NAME


class InvalidJointValuesError(InvalidRequestError):
    """Joint values of the wrong shape, or not finite."""

    default_code = ErrorCode.INVALID_JOINT_VALUES


class NoIkSolutionError(SarathiError):
    """No joint values within the limits reach the pose within the tolerances."""

    default_code = ErrorCode.NO_IK_SOLUTION


@dataclasses.dataclass(frozen=True)
class IkResult:
    """One inverse-kinematics solution.

    Attributes:
        q: every joint (active and passive), shape (n,), rad; within the limits.
        position_error_m: distance of the link's origin from the target's, m.
        orientation_error_rad: angle of the rotation from the link to the target, rad.
        iterations: solver iterations spent, over every seed tried.
        seeds_tried: start configurations tried (1: the given seed sufficed).
    """

    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    iterations: int
    seeds_tried: int


@dataclasses.dataclass
class _Attempt:
    """One descent: where it ended, its errors (m, rad), its steps, whether it converged."""

    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    iterations: int
    converged: bool

    @property
    def cost(self) -> float:
        return self.position_error_m**2 + self.orientation_error_rad**2


class Kinematics:
    """FK and IK of one robot.

    Args:
        urdf: a URDF file path, or the URDF text itself.
        active_joints: joints that IK moves, any order (kept in model order);
            default every non-mimic joint.
        tip_link: default link of `fk` and `ik`; default ``tcp`` if the model has
            it, else its last link.

    Raises:
        InvalidRequestError: the URDF cannot be used (unparsable, a joint of more than
            one coordinate such as continuous or floating), or unknown active joints.
        UnknownLinkError: ``tip_link`` is not a link of the model.
    """

    def __init__(
        self,
        urdf: str | os.PathLike[str],
        active_joints: Sequence[str] | None = None,
        tip_link: str | None = None,
    ) -> None:
        try:
            if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
                model = pin.buildModelFromXML(urdf, mimic=True)
            else:
                model = pin.buildModelFromUrdf(str(pathlib.Path(urdf)), mimic=True)
        except (RuntimeError, ValueError, OSError) as exc:
            raise InvalidRequestError(
                f"cannot build a kinematic model from the URDF: {exc}",
                hint="check that the file exists and is valid URDF (check_urdf)",
            ) from exc
        self._model = model
        self._data = model.createData()

        names = []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nq == 0:  # a mimic joint: follows its leader
                continue
            if joint.nq != 1 or joint.nv != 1:
                raise InvalidRequestError(
                    f"joint '{model.names[jid]}' has {joint.nq} coordinates ({joint.shortname()})",
                    hint="only revolute, prismatic, fixed and mimic joints are supported",
                )
            names.append(model.names[jid])
        #: every non-mimic joint, in model order (the order of q)
        self.joint_names: tuple[str, ...] = tuple(names)
        #: number of joint values in q
        self.dof = len(names)

        if active_joints is None:
            active = list(range(self.dof))
        else:
            unknown = [j for j in active_joints if j not in self.joint_names]
            if unknown or not active_joints or len(set(active_joints)) != len(active_joints):
                raise InvalidRequestError(
                    f"active joints {list(active_joints)} are not distinct joints of the model",
                    hint=f"joints: {', '.join(self.joint_names)}",
                    code=ErrorCode.INVALID_JOINT_NAMES,
                )
            active = sorted(self.joint_names.index(j) for j in active_joints)
        #: indices of the active joints in q
        self.active_indices = np.array(active, dtype=int)
        self.active_joints: tuple[str, ...] = tuple(self.joint_names[i] for i in active)
        self.passive_joints: tuple[str, ...] = tuple(j for j in self.joint_names if j not in self.active_joints)
        # a contiguous block is indexed with a slice: a view, no copy
        first, end = active[0], active[-1] + 1
        self._active = slice(first, end) if active == list(range(first, end)) else self.active_indices

        #: position limits of every joint, shape (n,), rad
        self.lower_limits_rad = np.array(model.lowerPositionLimit, dtype=float)
        self.upper_limits_rad = np.array(model.upperPositionLimit, dtype=float)
        #: velocity limits of every joint, shape (n,), rad/s
        self.velocity_limits_rad_s = np.array(model.velocityLimit, dtype=float)
        for limits in (self.lower_limits_rad, self.upper_limits_rad, self.velocity_limits_rad_s):
            limits.setflags(write=False)
        self._lo_a = self.lower_limits_rad[self._active].copy()
        self._hi_a = self.upper_limits_rad[self._active].copy()
        # a joint whose range spans a full turn can go round: its values modulo 2 pi
        full_turn = self._hi_a - self._lo_a >= _TWO_PI
        self._turn = np.where(full_turn, _TWO_PI, 0.0)
        self._full_turn = [int(i) for i in np.flatnonzero(full_turn)]
        self._eye_task = np.eye(6)  # J J^T is 6 x 6 (position, rotation) for any number of joints

        # frame names: a link wins over a joint frame of the same name
        self._frames: dict[str, int] = {}
        for links_only in (True, False):
            for fid, frame in enumerate(model.frames):
                if (frame.type == pin.FrameType.BODY or not links_only) and frame.name not in self._frames:
                    self._frames[frame.name] = fid
        #: every link name, in model order
        self.links: tuple[str, ...] = tuple(f.name for f in model.frames if f.type == pin.FrameType.BODY)
        if tip_link is None:
            tip_link = "tcp" if "tcp" in self.links else self.links[-1]
        self._frame_id(tip_link)
        #: default link of fk and ik
        self.tip_link = tip_link
        #: a configuration within the limits: zero where allowed, else the nearest limit
        self.neutral = np.clip(np.zeros(self.dof), self.lower_limits_rad, self.upper_limits_rad)
        self.neutral.setflags(write=False)
        self._tables: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    # ------------------------------------------------------------------ checks

    def _frame_id(self, link: str | None) -> int:
        name = self.tip_link if link is None else link
        fid = self._frames.get(name)
        if fid is None:
            raise UnknownLinkError(f"the robot has no link or frame '{name}'", hint=f"links: {', '.join(self.links)}")
        return fid

    def _joints(self, q: object, what: str = "joint values") -> np.ndarray:
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.dof,):
            raise InvalidJointValuesError(
                f"{what} have shape {arr.shape}, expected ({self.dof},)",
                hint=f"one value per joint, in this order: {', '.join(self.joint_names)}",
            )
        if not np.isfinite(arr).all():
            raise InvalidJointValuesError(
                f"{what} are not all finite: {arr.tolist()}", hint="no NaN or infinite values"
            )
        return arr

    @staticmethod
    def _pose(target: object) -> pin.SE3:
        if isinstance(target, pin.SE3):
            return target
        arr = np.asarray(target, dtype=float)
        if arr.shape != (4, 4) or not np.isfinite(arr).all():
            raise InvalidRequestError(
                f"a target pose must be a finite 4x4 transform, got shape {arr.shape}",
                hint="a homogeneous transform [[R, p], [0, 0, 0, 1]], metres",
            )
        (a, b, c, _), (d, e, f, _), (g, h, i, _), _ = arr.tolist()
        off_orthonormal = max(
            abs(a * a + b * b + c * c - 1.0), abs(d * d + e * e + f * f - 1.0), abs(g * g + h * h + i * i - 1.0),
            abs(a * d + b * e + c * f), abs(a * g + b * h + c * i), abs(d * g + e * h + f * i),
        )  # fmt: skip
        determinant = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
        if off_orthonormal > 1e-6 or determinant < 0.0:
            raise InvalidRequestError(
                "the target's rotation is not a rotation matrix", hint="orthonormal rows, determinant +1"
            )
        return pin.SE3(arr)

    # ------------------------------------------------------------------ limits

    def within_limits(self, q: object, tolerance: float = 0.0) -> bool:
        """True if every joint is within its position limits (widened by ``tolerance``, rad)."""
        arr = self._joints(q)
        return bool(
            (arr >= self.lower_limits_rad - tolerance).all() and (arr <= self.upper_limits_rad + tolerance).all()
        )

    def normalized(self, q: object) -> np.ndarray:
        """Joint values scaled to [0, 1] between their limits (0 lower, 1 upper), shape (n,).

        A value outside [0, 1] is a violated limit (the thesis's limit check).
        """
        arr = self._joints(q)
        return (arr - self.lower_limits_rad) / (self.upper_limits_rad - self.lower_limits_rad)

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Uniformly random values of every joint within its limits, shape (n,), rad."""
        return rng.uniform(self.lower_limits_rad, self.upper_limits_rad)

    # ------------------------------------------------------------------ FK

    def fk(self, q: object, link: str | None = None) -> np.ndarray:
        """Pose of ``link`` (default the tip link) in the root frame, 4x4, metres."""
        fid = self._frame_id(link)
        pin.forwardKinematics(self._model, self._data, self._joints(q))
        return pin.updateFramePlacement(self._model, self._data, fid).homogeneous

    def jacobian(self, q: object, link: str | None = None) -> np.ndarray:
        """Geometric Jacobian of ``link``'s origin in root-frame axes, shape (6, n): vx vy vz wx wy wz."""
        fid = self._frame_id(link)
        return pin.computeFrameJacobian(self._model, self._data, self._joints(q), fid, pin.LOCAL_WORLD_ALIGNED)

    # ------------------------------------------------------------------ IK

    def prepare(self, link: str | None = None) -> None:
        """Make the stored start configurations of ``link`` now (else on its first hard IK).

        About 4096 FK evaluations (some 30 ms); worth calling where a first IK must be fast.
        """
        self._table(self._frame_id(link))

    def ik(
        self,
        target: object,
        link: str | None = None,
        seed: object | None = None,
        *,
        position_tolerance: float = 1e-4,
        orientation_tolerance: float = 1e-3,
        max_seeds: int = 40,
        timeout_s: float = 0.1,
        random_seed: int | None = 0,
        extra_seeds: int = 2,
    ) -> IkResult:
        """Joint values that put ``link`` at ``target``, within the joint limits.

        Damped least squares (Levenberg-Marquardt) on the active joints; a step that
        would leave the limits stops the joints concerned at their limit and
        re-solves with the others (a joint whose range spans a full turn goes round
        instead). The given seed is tried first: if it converges, its solution is
        returned (it stays on the seed's branch, the continuity a path wants).
        Otherwise further seeds are tried: first stored random configurations whose
        pose is nearest the target, then fresh random ones (from ``random_seed``);
        once one converges, ``extra_seeds`` more are tried and the solution closest
        to the seed is returned. The search ends after ``max_seeds`` seeds or
        ``timeout_s``. A full-turn joint is shifted by 2 pi towards the seed when
        its limits allow.

        Args:
            target: pose of the link in the root frame, 4x4 (or a ``pin.SE3``), metres.
            link: link or frame name; default the tip link.
            seed: start configuration, shape (n,), rad, clipped into the limits; its
                passive joints are kept. Default `neutral`.
            position_tolerance: largest distance to the target, m.
            orientation_tolerance: largest rotation angle to the target, rad.
            max_seeds: start configurations to try at most (the seed included).
            timeout_s: wall-clock budget, s; the seed is always tried.
            random_seed: seeds the fresh random start configurations (None: entropy).
            extra_seeds: seeds tried after the first solution from another seed, to
                find one closer to the given seed.

        Raises:
            NoIkSolutionError: no seed converged (the hint gives the best errors reached).
            UnknownLinkError, InvalidJointValuesError, InvalidRequestError: bad arguments.
        """
        found, attempts, iterations, best = self._search(
            target, link, seed, position_tolerance, orientation_tolerance,
            max_seeds, timeout_s, random_seed, None, extra_seeds,
        )  # fmt: skip
        if not found:
            raise self._no_solution(best, attempts, position_tolerance, orientation_tolerance)
        q, e_pos, e_rot = found[0]
        return IkResult(q, e_pos, e_rot, iterations, attempts)

    def solutions(
        self,
        target: object,
        link: str | None = None,
        seed: object | None = None,
        *,
        max_solutions: int = 8,
        position_tolerance: float = 1e-4,
        orientation_tolerance: float = 1e-3,
        max_seeds: int = 100,
        timeout_s: float = 0.5,
        random_seed: int | None = 0,
    ) -> list[IkResult]:
        """Up to ``max_solutions`` distinct IK solutions, the closest to the seed first.

        As `ik`, but seeds are tried until ``max_solutions`` distinct solutions (more
        than 1 mrad apart in some joint) are found, ``max_seeds`` are spent or
        ``timeout_s`` has passed. Every result carries the search's totals.

        Raises:
            NoIkSolutionError: not a single solution was found.
        """
        found, attempts, iterations, best = self._search(
            target, link, seed, position_tolerance, orientation_tolerance,
            max_seeds, timeout_s, random_seed, max(1, max_solutions),
        )  # fmt: skip
        if not found:
            raise self._no_solution(best, attempts, position_tolerance, orientation_tolerance)
        return [IkResult(q, e_pos, e_rot, iterations, attempts) for q, e_pos, e_rot in found]

    @staticmethod
    def _no_solution(best: _Attempt | None, attempts: int, ptol: float, otol: float) -> NoIkSolutionError:
        detail = "no seed was tried"
        if best is not None:
            detail = f"best reached {best.position_error_m * 1e3:.3g} mm, {best.orientation_error_rad * 1e3:.3g} mrad"
        return NoIkSolutionError(
            f"no joint values within the limits reach the pose to {ptol * 1e3:g} mm / {otol * 1e3:g} mrad "
            f"({attempts} seeds tried)",
            hint=f"{detail}; the pose may be out of reach or outside the joint limits",
        )

    def _search(
        self,
        target: object,
        link: str | None,
        seed: object | None,
        ptol: float,
        otol: float,
        max_seeds: int,
        timeout_s: float,
        random_seed: int | None,
        wanted: int | None,
        extra_seeds: int = 0,
    ) -> tuple[list[tuple[np.ndarray, float, float]], int, int, _Attempt | None]:
        """Try start configurations in turn. ``wanted``: None as `ik`, else as `solutions`.

        Returns the solutions (q, position error, orientation error), closest to the
        seed first; the seeds tried; the iterations spent; the best attempt.
        """
        fid = self._frame_id(link)
        goal = self._pose(target)
        q_seed = self.neutral if seed is None else self._joints(seed, "seed joint values")
        if not (ptol > 0.0 and otol > 0.0):
            raise InvalidRequestError("IK tolerances must be positive", hint="e.g. 1e-4 m and 1e-3 rad")
        q_seed = np.clip(q_seed, self.lower_limits_rad, self.upper_limits_rad)
        deadline = time.perf_counter() + timeout_s
        found: list[tuple[np.ndarray, float, float]] = []
        best: _Attempt | None = None
        attempts = iterations = first_found = 0
        for start in self._starts(q_seed, fid, goal, random_seed):
            attempt = self._solve(start, goal, fid, ptol, otol)
            attempts += 1
            iterations += attempt.iterations
            if best is None or attempt.cost < best.cost:
                best = attempt
            if attempt.converged:
                q = self._towards(attempt.q, q_seed)
                if all(np.abs(q - other).max() > 1e-3 for other, _, _ in found):
                    found.append((q, attempt.position_error_m, attempt.orientation_error_rad))
                first_found = first_found or attempts
            if wanted is None:  # ik(): the seed's own solution, or the best of a few more
                if first_found == 1 or (first_found and attempts - first_found >= extra_seeds):
                    break
            elif len(found) >= wanted:
                break
            if attempts >= max_seeds or time.perf_counter() > deadline:
                break
        if len(found) > 1:
            found.sort(key=lambda s: float(np.dot(s[0] - q_seed, s[0] - q_seed)))
        return found, attempts, iterations, best

    def _starts(self, q_seed: np.ndarray, fid: int, goal: pin.SE3, random_seed: int | None) -> Iterator[np.ndarray]:
        """Start configurations: the seed, then stored samples nearest the goal, then random ones.

        The samples (seeded random configurations and their poses, made on first use
        for each link) are taken nearest pose first. The passive joints are the seed's.
        """
        yield q_seed.copy()
        table_q, features, squared_norms = self._table(fid)
        distance = squared_norms - 2.0 * np.dot(features, _pose_features(goal.rotation, goal.translation))
        nearest = np.argpartition(distance, _NEAREST)[:_NEAREST]
        for i in nearest[np.argsort(distance[nearest])]:
            start = q_seed.copy()
            start[self._active] = table_q[i]
            yield start
        rng = np.random.default_rng(random_seed)
        while True:
            start = q_seed.copy()
            start[self._active] = rng.uniform(self._lo_a, self._hi_a)
            yield start

    def _table(self, fid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Seeded random configurations of the active joints, their poses of frame ``fid`` as
        features (`_pose_features`) and the features' squared norms."""
        table = self._tables.get(fid)
        if table is None:
            began = time.perf_counter()
            rng = np.random.default_rng(_TABLE_RANDOM_SEED)
            table_q = rng.uniform(self._lo_a, self._hi_a, size=(_TABLE_SIZE, len(self._lo_a)))
            features = np.empty((_TABLE_SIZE, 12))
            q = self.neutral.copy()
            for i, qa in enumerate(table_q):
                q[self._active] = qa
                pin.forwardKinematics(self._model, self._data, q)
                placement = pin.updateFramePlacement(self._model, self._data, fid)
                features[i] = _pose_features(placement.rotation, placement.translation)
            table = (table_q, features, np.einsum("ij,ij->i", features, features))
            self._tables[fid] = table
            logger.debug(
                "%d start configurations for %s in %.0f ms",
                _TABLE_SIZE,
                self._model.frames[fid].name,
                (time.perf_counter() - began) * 1e3,
            )
        return table

    def _towards(self, q: np.ndarray, q_seed: np.ndarray) -> np.ndarray:
        """Shift full-turn joints by multiples of 2 pi towards the seed, within the limits."""
        if not self._full_turn:
            return q
        qa, sa = q[self._active], q_seed[self._active]  # qa: a view or a copy, written back
        for i in self._full_turn:
            value, wanted = float(qa[i]), float(sa[i])
            if abs(value - wanted) <= math.pi:
                continue
            turns = round((wanted - value) / _TWO_PI)
            for k in (turns, turns - 1 if turns > 0 else turns + 1):
                shifted = value + k * _TWO_PI
                if k and self._lo_a[i] <= shifted <= self._hi_a[i]:
                    qa[i] = shifted
                    break
        q[self._active] = qa
        return q

    def _solve(self, q: np.ndarray, goal: pin.SE3, fid: int, ptol: float, otol: float) -> _Attempt:
        """One damped-least-squares descent from ``q`` (modified in place).

        The error is the target seen from the link (position, and rotation vector,
        in the link's frame) against the link's LOCAL Jacobian. Written for speed
        (about 15 us a step): np.dot rather than @, LAPACK directly, few temporaries.
        """
        model, data, act = self._model, self._data, self._active
        lo, hi, turn, eye = self._lo_a, self._hi_a, self._turn, self._eye_task
        local = pin.LOCAL
        dot, minimum, maximum, where, hypot, sqrt = np.dot, np.minimum, np.maximum, np.where, math.hypot, math.sqrt
        log3, update_placement, joint_jacobians, frame_jacobian = (
            pin.log3, pin.updateFramePlacement, pin.computeJointJacobians, pin.getFrameJacobian
        )  # fmt: skip
        posv = _posv
        max_step2 = _MAX_STEP_RAD**2
        err = np.empty(6)
        best_cost = math.inf
        stall = it = 0
        e_pos = e_rot = math.inf
        kept: _Attempt | None = None  # the best solution yet, while polishing it
        polished = 0
        while it < _MAX_ITERATIONS:
            it += 1
            joint_jacobians(model, data, q)  # also the joint placements
            delta = update_placement(model, data, fid).actInv(goal)  # the target seen from the link
            err[:3] = delta.translation
            err[3:] = log3(delta.rotation)
            e = err.tolist()
            e_pos = hypot(e[0], e[1], e[2])
            e_rot = hypot(e[3], e[4], e[5])
            cost = e_pos * e_pos + e_rot * e_rot
            within = e_pos <= ptol and e_rot <= otol
            if within:
                if kept is not None and cost >= kept.cost:  # polishing no longer helps
                    kept.iterations = it
                    return kept
                if (e_pos <= _POLISH * ptol and e_rot <= _POLISH * otol) or polished == _POLISH_STEPS:
                    return _Attempt(q, e_pos, e_rot, it, True)
                # a few more steps, so that a solution is well inside the tolerances
                kept = _Attempt(q.copy(), e_pos, e_rot, it, True)
                polished += 1
            elif kept is not None:
                kept.iterations = it
                return kept
            if cost < _PROGRESS * best_cost or within:
                best_cost, stall = cost, 0
            else:
                stall += 1
                if stall >= _STALL_ITERATIONS:
                    break
            ja = frame_jacobian(model, data, fid, local)[:, act]
            # Levenberg-Marquardt with the damping proportional to the squared error
            # (Sugihara 2011): far away the steps are damped, close by it is Gauss-Newton
            damping = eye * (_DAMPING * cost + _DAMPING_MIN)
            step = dot(ja.T, posv(dot(ja, ja.T) + damping, err)[1])
            size2 = dot(step, step)
            if size2 > max_step2:
                step *= sqrt(max_step2 / size2)
            now = q[act]
            qa = now + step
            clamped = minimum(maximum(qa, lo), hi)
            if clamped.tolist() != qa.tolist():  # a joint would leave its range
                # a full-turn joint goes round instead of stopping
                qa = where(qa > hi, qa - turn, where(qa < lo, qa + turn, qa))
                out = (qa < lo) | (qa > hi)
                if out.any():
                    # the others stop at their limit, and the rest of the arm makes up for them
                    ja = ja.copy()
                    ja[:, out] = 0.0
                    step = dot(ja.T, posv(dot(ja, ja.T) + damping, err)[1])
                    size2 = dot(step, step)
                    if size2 > max_step2:
                        step *= sqrt(max_step2 / size2)
                    qa = where(out, qa, now + step)
                    qa = where(qa > hi, qa - turn, where(qa < lo, qa + turn, qa))
                    qa = minimum(maximum(qa, lo), hi)
                clamped = qa
            q[act] = clamped
        if kept is not None:
            return kept
        return _Attempt(q, e_pos, e_rot, it, False)


# Tuned on 500 random reachable poses of the KR5's tcp from random seeds, counting
# iterations (bench/ik.py measures the time): a median of 12 iterations per IK.
#: stored random configurations per link, for start configurations near a target
_TABLE_SIZE = 4096
_TABLE_RANDOM_SEED = 20240611
#: stored configurations tried (nearest pose first) before fresh random ones
_NEAREST = 8
#: weight of the rotation matrix against the position in the pose distance, m
_ROTATION_WEIGHT_M = 0.15
_MAX_ITERATIONS = 100
#: an attempt ends after this many steps in a row without a 1 % lower error
_STALL_ITERATIONS = 3
_PROGRESS = 0.99
#: damping = _DAMPING * squared error + _DAMPING_MIN (errors in m and rad)
_DAMPING = 0.02
_DAMPING_MIN = 1e-6
#: a solution within the tolerances but not within this fraction of them gets up to
#: _POLISH_STEPS more steps, while they lower the error
_POLISH = 0.1
_POLISH_STEPS = 3
#: largest step of the active joints (2-norm), rad
_MAX_STEP_RAD = 1.0


def _pose_features(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """A pose as a 12-vector whose Euclidean distances compare poses: position, weighted rotation."""
    return np.concatenate((translation, _ROTATION_WEIGHT_M * rotation.ravel()))
