"""Payload estimation from joint torques at rest, on Pinocchio. Pure Python, no ROS.

Model. At rest (q̇ = q̈ = 0) the motor torques of the joints that carry a link are
the robot's own gravity torques plus those of the payload on the link::

    tau = g_robot(q) + A(q) theta,      theta = (m, m c_x, m c_y, m c_z)

``g_robot`` is Pinocchio's generalized gravity (RNEA at zero velocity and
acceleration) of the robot's own model, and ``A`` (k, 4) the payload regressor: a
point mass ``m`` at ``c`` (m, in the link's frame) needs the force ``-m g_l`` and
the moment ``c x (-m g_l) = [g_l]x (m c)`` at the link's origin (``g_l`` gravity in
the link's frame), which the joints supply through the link's Jacobian ``J`` (6, k,
in the link's frame)::

    A = [ -J_lin^T g_l ,  J_ang^T [g_l]x ]

Exactly linear in ``theta``, and independent of the payload's rotational inertia.
Only samples at rest are used: ``/joint_states`` carries no velocities, and
accelerations differentiated twice from 250 Hz encoder readings are far too noisy
for an RNEA model (2e-5 rad of noise gives about 3 rad/s^2). On the simulator the
torques at rest of the unloaded robot equal Pinocchio's gravity to 2e-5..5e-5 N m rms
(2e-5 rad of encoder noise; test/test_parameter_estimator.py).

Estimate. A sample is at rest when no joint moves around it (`rest_mask`, looking
ahead as well as back). Rest samples are grouped into poses (consecutive samples within
`PayloadOptions.pose_tolerance_rad`); each pose is averaged into one sample, so
samples that share one pose's model error count once. The poses' rows are stacked
and solved by least squares with a truncated SVD of the column-scaled regressor;
the residual variance gives the covariance of ``theta``, and the delta method that
of ``c = (m c) / m``. A direction of ``theta`` whose singular value is below
`PayloadOptions.rcond` times the largest is unobservable: at one pose the component
of ``c`` along gravity is (only the moment of the weight shows). A component whose
overlap with the unobservable directions (orthonormal in kg and kg m) exceeds
`PayloadOptions.null_tolerance` is reported as not observable (NaN, std inf)
instead of being invented.

Units: rad, N m, kg, m, s. Arrays of joint values are in `PayloadModel.joint_names`
order; torques in `PayloadModel.torque_joints` order.
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from sarathi_core.framework.errors import ErrorCode, InvalidRequestError, NotReadyError, SarathiError

logger = logging.getLogger(__name__)

#: the links a payload hangs on when none is named, in order of preference (as the simulator's)
FLANGE_LINKS = ("flange", "tool0")


class NotObservableError(SarathiError):
    """The samples do not determine the payload (e.g. no joint that the payload's weight turns)."""

    default_code = ErrorCode.NOT_AVAILABLE


class RejectedSample(SarathiError):
    """A sample that cannot be used (NaN, missing efforts, other joints); its `reason` names why."""

    default_code = ErrorCode.INVALID_JOINT_VALUES

    def __init__(self, message: str, reason: str, code: ErrorCode | None = None) -> None:
        super().__init__(message, code=code)
        self.reason = reason


@dataclasses.dataclass(frozen=True)
class PayloadOptions:
    """Tunables of the estimate.

    Attributes:
        rcond: relative singular value (of the column-scaled regressor) below which a
            direction of (m, m c) counts as unobservable.
        null_tolerance: largest overlap (0..1) of a parameter with the unobservable
            directions for it still to be reported.
        pose_tolerance_rad: rest samples within this of a pose's first sample (every
            joint) are averaged into that pose, rad.
        mass_significance: the centre of mass is reported only when the mass exceeds
            this many of its standard deviations (and `min_mass_kg`).
        min_mass_kg: smallest mass whose centre of mass is reported, kg.
    """

    rcond: float = 1e-3
    null_tolerance: float = 0.05
    pose_tolerance_rad: float = 0.005
    mass_significance: float = 5.0
    min_mass_kg: float = 0.01


@dataclasses.dataclass(frozen=True)
class PayloadEstimate:
    """The payload on a link, with its confidence.

    Attributes:
        link: the link that carries it; `com_m` is in its frame.
        mass_kg, mass_std_kg: the mass and one standard deviation, kg.
        com_m: centre of mass in the link's frame, shape (3,), m; NaN where not observable.
        com_std_m: one standard deviation per component, shape (3,), m; inf where not observable.
        com_observable: per component, shape (3,), bool.
        samples: rest samples used; poses: the distinct poses among them.
        residual_rms_nm: rms of the torques the estimate leaves unexplained, N m.
        condition_number: of the column-scaled regressor over its observable directions.
        note: why components are not observable ("" when all are).
    """

    link: str
    mass_kg: float
    mass_std_kg: float
    com_m: np.ndarray
    com_std_m: np.ndarray
    com_observable: np.ndarray
    samples: int
    poses: int
    residual_rms_nm: float
    condition_number: float
    note: str = ""

    def describe(self) -> str:
        """One line for people: the mass, the centre of mass (or why not), the evidence."""
        parts = []
        for axis, value, std, seen in zip("xyz", self.com_m, self.com_std_m, self.com_observable):
            parts.append(f"{axis} {value:+.4f} ± {std:.4f}" if seen else f"{axis} not observable")
        return (
            f"payload on {self.link}: {self.mass_kg:.4f} ± {self.mass_std_kg:.4f} kg, centre of mass "
            f"{', '.join(parts)} m (link frame); from {self.samples} samples at rest in {self.poses} "
            f"pose(s), residual {self.residual_rms_nm:.2g} N m" + (f"; {self.note}" if self.note else "")
        )


class PayloadModel:
    """The robot's gravity model and the payload regressor of one link.

    Args:
        urdf_text: the URDF (as on ``/robot_description``), built as `Kinematics` builds it:
            Pinocchio with ``mimic=True``, where a mimic joint has no coordinate of its own.
        payload_link: the link (or frame) that carries the payload; "" picks
            ``flange`` or ``tool0`` if the model has one, else the child link of its
            last joint (the simulator's rule).

    Raises:
        InvalidRequestError: the URDF cannot be used, or the link is not in it
            (code INVALID_LINK_NAME), or no joint carries it.
    """

    def __init__(self, urdf_text: str, payload_link: str = "") -> None:
        try:
            model = pin.buildModelFromXML(urdf_text, mimic=True)
        except (RuntimeError, ValueError) as exc:
            raise InvalidRequestError(
                f"cannot build a dynamic model from the robot description: {exc}",
                hint="check that the robot description is valid URDF",
            ) from exc
        self._model, self._data = model, model.createData()
        joints = [j for j in range(1, model.njoints) if model.joints[j].nq == 1]  # mimic joints: nq 0
        #: every non-mimic joint, in model order (the order of q)
        self.joint_names: tuple[str, ...] = tuple(model.names[j] for j in joints)
        self._q_index = np.array([model.joints[j].idx_q for j in joints], dtype=int)
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        if not payload_link:
            payload_link = next((name for name in FLANGE_LINKS if name in links), "")
            if not payload_link and joints:
                last = joints[-1]
                payload_link = next(
                    f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == last
                )
        if not model.existFrame(payload_link):
            raise InvalidRequestError(
                f"the robot has no link '{payload_link}' to carry a payload",
                hint=f"set payload_link to one of: {', '.join(links)}",
                code=ErrorCode.INVALID_LINK_NAME,
            )
        #: the link that carries the payload
        self.payload_link = payload_link
        self._frame = model.getFrameId(payload_link)
        supports = [j for j in model.supports[model.frames[self._frame].parentJoint] if j in joints]
        if not supports:
            raise InvalidRequestError(
                f"no joint carries '{payload_link}': its payload shows in no torque",
                hint="name a link beyond at least one joint",
            )
        #: the joints between the base and the link, whose torques the payload changes (model order)
        self.torque_joints: tuple[str, ...] = tuple(model.names[j] for j in supports)
        self._v_index = np.array([model.joints[j].idx_v for j in supports], dtype=int)
        self._gravity = np.array(model.gravity.linear, dtype=float)

    @property
    def dof(self) -> int:
        """Number of joint values in q."""
        return len(self.joint_names)

    def q_of(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration vector of joint values in `joint_names` order."""
        full = np.zeros(self._model.nq)
        full[self._q_index] = q
        return full

    def rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The robot's own gravity torques and the payload regressor at rest at `q`.

        Args:
            q: joint values, shape (dof,), rad.

        Returns:
            (g, A): gravity torques of `torque_joints`, shape (k,), N m; the regressor,
            shape (k, 4), such that the payload's torques are ``A @ (m, m c_x, m c_y, m c_z)``.
        """
        model, data = self._model, self._data
        qp = self.q_of(q)
        g = pin.computeGeneralizedGravity(model, data, qp)[self._v_index]
        pin.computeJointJacobians(model, data, qp)  # and the forward kinematics
        rotation = pin.updateFramePlacement(model, data, self._frame).rotation
        jacobian = pin.getFrameJacobian(model, data, self._frame, pin.LOCAL)[:, self._v_index]
        g_link = rotation.T @ self._gravity
        regressor = np.empty((len(self._v_index), 4))
        regressor[:, 0] = -jacobian[:3].T @ g_link
        regressor[:, 1:] = jacobian[3:].T @ _skew(g_link)
        return g, regressor

    def payload_torques(self, q: np.ndarray, mass_kg: float, com_m: Sequence[float]) -> np.ndarray:
        """Torques of `torque_joints` (k,), N m, that a point mass `mass_kg` at `com_m` (link frame, m) adds at rest."""
        _, regressor = self.rows(np.asarray(q, dtype=float))
        return regressor @ np.concatenate(([mass_kg], mass_kg * np.asarray(com_m, dtype=float)))


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def estimate_payload(
    model: PayloadModel,
    q: np.ndarray,
    tau: np.ndarray,
    samples: Sequence[int] | np.ndarray | None = None,
    options: PayloadOptions | None = None,
) -> PayloadEstimate:
    """Least-squares payload from poses at rest (see the module docstring).

    Args:
        model: the robot and its payload link.
        q: joint values of each pose, shape (n, dof), rad.
        tau: measured torques of `model.torque_joints` at each pose, shape (n, k), N m.
        samples: raw samples averaged into each pose, shape (n,) (reported only); None: one each.
        options: tunables; None means the defaults.

    Raises:
        NotObservableError: no pose, or the mass is not determined by them.
    """
    o = options or PayloadOptions()
    q, tau = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(tau, dtype=float))
    if len(q) == 0:
        raise NotObservableError("no samples at rest", hint="hold the robot still for a moment")
    if q.shape[1] != model.dof or tau.shape != (len(q), len(model.torque_joints)):
        raise InvalidRequestError(
            f"q {q.shape} and tau {tau.shape} do not fit the model "
            f"({model.dof} joints, {len(model.torque_joints)} torques)",
            code=ErrorCode.INVALID_JOINT_VALUES,
        )
    blocks = [model.rows(qk) for qk in q]
    y = np.concatenate([tk - g for tk, (g, _) in zip(tau, blocks)])
    a = np.concatenate([regressor for _, regressor in blocks])

    scale = np.linalg.norm(a, axis=0)
    scale = np.maximum(scale, 1e-9 * scale.max()) if scale.max() > 0.0 else np.ones(4)  # a column of ~0 stays ~0
    u, s, vt = np.linalg.svd(a / scale, full_matrices=False)
    rank = int(np.sum(s > o.rcond * s[0])) if s[0] > 0.0 else 0
    # unobservable directions, orthonormal in theta's own coordinates (kg, kg m): a near-zero column
    # blown up by the scaling would otherwise seem to mix every parameter into them
    null = np.linalg.qr(vt[rank:].T / scale[:, None])[0] if rank < 4 else np.zeros((4, 0))
    observable = np.linalg.norm(null, axis=1) <= o.null_tolerance
    if rank == 0 or not observable[0]:
        raise NotObservableError(
            f"the {len(q)} pose(s) at rest do not determine the mass (regressor rank {rank})",
            hint=f"hold the arm still in poses where the weight on {model.payload_link} "
            "turns a joint (not with every loaded axis vertical)",
        )
    v_r, s_r = vt[:rank].T, s[:rank]
    # a least-squares solution, then the one without unobservable components (the minimum-norm one in
    # kg and kg m: the scaled problem's own would move the observable components along a tilted null space)
    keep = np.eye(4) - null @ null.T
    theta = keep @ (((v_r / s_r) @ (u[:, :rank].T @ y)) / scale)
    residual = y - a @ theta
    dof = len(y) - rank
    if dof > 0:
        sigma2 = float(residual @ residual) / dof
        covariance = keep @ (sigma2 * ((v_r / s_r**2) @ v_r.T) / np.outer(scale, scale)) @ keep.T
    else:  # as many rows as parameters: no residual to judge by
        covariance = np.full((4, 4), math.inf)

    mass = float(theta[0])
    mass_std = math.sqrt(max(covariance[0, 0], 0.0))
    com, com_std = np.full(3, math.nan), np.full(3, math.inf)
    located = mass > max(o.min_mass_kg, o.mass_significance * mass_std)
    com_observable = observable[1:] & located
    note = ""
    if not located:
        note = (
            f"no centre of mass: the mass is not above {o.min_mass_kg:g} kg and {o.mass_significance:g} "
            "of its standard deviations"
        )
    elif not com_observable.all():
        direction = null[1:, 0] / np.linalg.norm(null[1:, 0])  # an unobservable direction of m c, link frame
        note = (
            f"the pose(s) seen do not show the centre of mass along {np.round(direction, 3).tolist()} "
            f"(link frame; at one pose: along gravity): hold {model.payload_link} still in other orientations"
        )
    if located:
        h = theta[1:]
        c = h / mass
        jac = np.hstack([-c[:, None] / mass, np.eye(3) / mass])  # d c / d theta, (3, 4)
        cov_c = jac @ covariance @ jac.T
        std = np.sqrt(np.maximum(np.diag(cov_c), 0.0))
        com = np.where(com_observable, c, math.nan)
        com_std = np.where(com_observable, std, math.inf)
    return PayloadEstimate(
        link=model.payload_link,
        mass_kg=mass,
        mass_std_kg=mass_std,
        com_m=com,
        com_std_m=com_std,
        com_observable=com_observable,
        samples=int(np.sum(samples)) if samples is not None else len(q),
        poses=len(q),
        residual_rms_nm=float(np.sqrt(np.mean(residual**2))),
        condition_number=float(s_r[0] / s_r[-1]),
        note=note,
    )


def rest_mask(t_s: np.ndarray, q: np.ndarray, rest_speed_rad_s: float, rest_time_s: float) -> np.ndarray:
    """Which samples are at rest: every joint stays within ``rest_speed_rad_s * rest_time_s`` (its range)
    over the ``rest_time_s`` before and after the sample, both covered by samples.

    The look-ahead keeps out the samples where a motion is about to start (accelerating,
    yet still near the pose); the look-back those where one has just ended.

    Args:
        t_s: stamps, shape (n,), s, increasing.
        q: joint values, shape (n, dof), rad.

    Returns:
        shape (n,), bool.
    """
    n = len(t_s)
    if n == 0:
        return np.zeros(0, dtype=bool)
    first = np.searchsorted(t_s, t_s - rest_time_s, side="left")
    last = np.searchsorted(t_s, t_s + rest_time_s, side="right")  # exclusive
    covered = (t_s - t_s[0] >= rest_time_s) & (t_s[-1] - t_s >= rest_time_s)
    spread = _range_max(q, first, last) - _range_min(q, first, last)
    return covered & np.all(spread <= rest_speed_rad_s * rest_time_s, axis=1)


def _range_max(x: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """max(x[first[i]:last[i]]) per i and column, by a sparse table (O(n log n)); x (n, d), ranges non-empty."""
    level = np.floor(np.log2(np.maximum(last - first, 1))).astype(int)
    levels = [x]  # levels[j][i] = max(x[i:i + 2**j]), up to the longest range
    while len(levels) <= level.max():
        half = 2 ** (len(levels) - 1)
        previous = levels[-1]
        levels.append(np.maximum(previous[:-half], previous[half:]))
    out = np.empty((len(first), x.shape[1]))
    for j in np.unique(level):
        rows = np.flatnonzero(level == j)
        out[rows] = np.maximum(levels[j][first[rows]], levels[j][last[rows] - 2**j])
    return out


def _range_min(x: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    return -_range_max(-x, first, last)


def pose_groups(q: np.ndarray, at_rest: np.ndarray, tolerance_rad: float) -> list[np.ndarray]:
    """The rest samples split into poses: runs of consecutive rest samples, each split again where a
    sample leaves the run's first sample by more than `tolerance_rad` (a slow drift). Indices, in order."""
    rest = np.flatnonzero(at_rest)
    if len(rest) == 0:
        return []
    runs = np.split(rest, np.flatnonzero(np.diff(rest) > 1) + 1)
    groups = []
    for run in runs:
        while len(run):
            away = np.max(np.abs(q[run] - q[run[0]]), axis=1) > tolerance_rad
            cut = int(np.argmax(away)) if away.any() else len(run)
            groups.append(run[:cut])
            run = run[cut:]
    return groups


class _Sample:
    __slots__ = ("t_s", "q", "tau")

    def __init__(self, t_s: float, q: np.ndarray, tau: np.ndarray) -> None:
        self.t_s, self.q, self.tau = t_s, q, tau


class PayloadWindow:
    """The last `window_s` of joint samples and the payload estimated from those at rest.

    Args:
        model: the robot and its payload link.
        window_s: length of the window, s.
        rest_speed_rad_s, rest_time_s: see `rest_mask`.
        min_samples: fewest samples at rest for an estimate.
        options: tunables of `estimate_payload`; None means the defaults.

    Not thread-safe: callers serialise `add` and `estimate`.
    """

    #: most samples held whatever the window (60 s at 1 kHz)
    MAX_SAMPLES = 60_000

    def __init__(
        self,
        model: PayloadModel,
        window_s: float = 10.0,
        rest_speed_rad_s: float = 0.01,
        rest_time_s: float = 0.1,
        min_samples: int = 100,
        options: PayloadOptions | None = None,
    ) -> None:
        self.model = model
        self.window_s, self.rest_speed_rad_s, self.rest_time_s = window_s, rest_speed_rad_s, rest_time_s
        self.min_samples = min_samples
        self.options = options or PayloadOptions()
        self._samples: collections.deque[_Sample] = collections.deque(maxlen=self.MAX_SAMPLES)
        #: samples rejected since the window was made, by reason
        self.dropped: collections.Counter[str] = collections.Counter()

    def __len__(self) -> int:
        return len(self._samples)

    @property
    def newest_s(self) -> float | None:
        return self._samples[-1].t_s if self._samples else None

    def clear(self) -> None:
        """Forget every sample (say, after the payload changed)."""
        self._samples.clear()

    def add(self, t_s: float, names: Sequence[str], positions: Sequence[float], efforts: Sequence[float]) -> None:
        """Take one joint-state sample; a bad one is counted in `dropped` and raised.

        Args:
            t_s: its stamp, s.
            names: joint names, in the order of `positions` and `efforts`.
            positions: joint values, rad; every joint of the model must be there.
            efforts: measured torques, N m; every joint of `model.torque_joints` must have one.

        Raises:
            RejectedSample: not finite, too few efforts, joints of another robot, or not newer.
        """
        try:
            self._samples.append(self._sample(t_s, names, positions, efforts))
        except RejectedSample as exc:
            self.dropped[exc.reason] += 1
            raise
        horizon = self._samples[-1].t_s - self.window_s
        while self._samples and self._samples[0].t_s < horizon:
            self._samples.popleft()

    def _sample(
        self, t_s: float, names: Sequence[str], positions: Sequence[float], efforts: Sequence[float]
    ) -> _Sample:
        if len(positions) != len(names):
            raise RejectedSample(f"{len(positions)} positions for {len(names)} names", "malformed")
        if len(efforts) != len(names):
            raise RejectedSample(
                f"{len(efforts)} efforts for {len(names)} names (torques are needed)", "missing efforts"
            )
        column = {name: i for i, name in enumerate(names)}
        missing = [n for n in self.model.joint_names if n not in column]
        if missing:
            raise RejectedSample(
                f"the sample lacks joint(s) {', '.join(missing)} of the robot description",
                "wrong joint names",
                ErrorCode.INVALID_JOINT_NAMES,
            )
        q = np.array([positions[column[n]] for n in self.model.joint_names], dtype=float)
        tau = np.array([efforts[column[n]] for n in self.model.torque_joints], dtype=float)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(tau)) and math.isfinite(t_s)):
            raise RejectedSample("a position, effort or stamp is not finite", "not finite")
        if self._samples and t_s <= self._samples[-1].t_s:
            raise RejectedSample(f"stamp {t_s:.6f} s is not newer than the last", "out of order")
        return _Sample(t_s, q, tau)

    def poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rest samples of the window averaged per pose: q (p, dof), tau (p, k), samples per pose (p,)."""
        samples = list(self._samples)
        k = len(self.model.torque_joints)
        if not samples:
            return np.empty((0, self.model.dof)), np.empty((0, k)), np.empty(0, dtype=int)
        t = np.array([s.t_s for s in samples])
        q = np.array([s.q for s in samples])
        tau = np.array([s.tau for s in samples])
        groups = pose_groups(
            q, rest_mask(t, q, self.rest_speed_rad_s, self.rest_time_s), self.options.pose_tolerance_rad
        )
        return (
            np.array([q[g].mean(axis=0) for g in groups]).reshape(-1, self.model.dof),
            np.array([tau[g].mean(axis=0) for g in groups]).reshape(-1, k),
            np.array([len(g) for g in groups], dtype=int),
        )

    def estimate(self) -> PayloadEstimate:
        """The payload from the window's rest samples.

        Raises:
            NotReadyError: no samples yet, or fewer than `min_samples` at rest (the robot moves).
            NotObservableError: the poses do not determine the mass.
        """
        if not self._samples:
            raise NotReadyError(
                "no joint states with torques yet", hint="start the robot component; /joint_states must carry efforts"
            )
        q, tau, counts = self.poses()
        if counts.sum() < self.min_samples:
            span = self._samples[-1].t_s - self._samples[0].t_s
            period = span / (len(self._samples) - 1) if len(self._samples) > 1 else 0.02
            raise NotReadyError(
                f"the robot moves: {int(counts.sum())} of {len(self._samples)} samples of the last {span:.1f} s "
                f"are at rest, {self.min_samples} are needed",
                hint=f"hold the robot still for about {2 * self.rest_time_s + self.min_samples * period:.1f} s "
                f"(samples every {period * 1e3:.0f} ms), or lower min_samples / raise rest_speed_rad_s",
            )
        return estimate_payload(self.model, q, tau, counts, self.options)
