"""A lower bound on the duration of any motion along a path within joint limits.

Used to check the generators (tests, ``bench/trajectory.py``), not by them: it is an
algorithm independent of TOPP-RA's reachability analysis, the classic numerical
integration of the phase plane (Bobrow, Dubowsky and Gibson 1985; Pham's TOPP),
done on a fine uniform grid of the path parameter s.

With x = ds/dt squared and u = d2s/dt2, joint j moves at p_j'(s) sqrt(x) and
accelerates at p_j'(s) u + p_j''(s) x. The maximum velocity curve (MVC) is the
largest x at which some u satisfies every joint's velocity and acceleration limit.
Every feasible motion that starts and ends at rest lies below the curve integrated
backwards from the end at the largest deceleration and below the curve integrated
forwards from the start at the largest acceleration, both clipped to the MVC; the
pointwise minimum of the two is therefore above every feasible profile, and the
duration along it, integral ds / sqrt(x), below every feasible duration (up to the
O(ds) error of the explicit integration, which the fine grid keeps small).
"""

from __future__ import annotations

import numpy as np


def minimum_duration(path, velocity: np.ndarray, acceleration: np.ndarray, points: int = 50_000) -> float:
    """A lower bound on the rest-to-rest duration along `path` within the joint limits, s.

    Args:
        path: a geometric path, ``path(s, order)`` -> shape (m, dof), s in ``path.path_interval``.
        velocity, acceleration: joint limits, shape (dof,), rad/s and rad/s^2.
        points: grid points on s (the spline's knots are added).
    """
    s_start, s_end = path.path_interval
    knots = getattr(path, "knots", np.array([s_start, s_end]))
    s = np.union1d(np.linspace(s_start, s_end, points), knots)
    ds = np.diff(s)
    d1, d2 = path(s, 1), path(s, 2)
    v = np.asarray(velocity, dtype=float)
    a = np.asarray(acceleration, dtype=float)
    moving = np.abs(d1) > 1e-12
    inv = np.where(moving, 1.0 / np.where(moving, d1, 1.0), 0.0)
    # per joint, u in [lo0 + lo1 x, hi0 + hi1 x] when the joint moves; |p''| x <= a when it does not
    lo0, hi0 = -a * np.abs(inv), a * np.abs(inv)
    lo1 = hi1 = -d2 * inv

    with np.errstate(divide="ignore", invalid="ignore"):
        x_velocity = np.min(np.where(moving, (v / np.where(moving, d1, 1.0)) ** 2, np.inf), axis=1)
        x_still = np.min(np.where(~moving & (np.abs(d2) > 1e-12), a / np.abs(d2), np.inf), axis=1)
        # lo_j(x) <= hi_k(x) for every pair of moving joints: (lo1_j - hi1_k) x <= hi0_k - lo0_j
        slope = lo1[:, :, None] - hi1[:, None, :]
        room = hi0[:, None, :] - lo0[:, :, None]
        pair = moving[:, :, None] & moving[:, None, :] & (slope > 0.0)
        x_pairs = np.min(np.where(pair, room / np.where(pair, slope, 1.0), np.inf), axis=(1, 2))
    mvc = np.minimum(np.minimum(x_velocity, x_still), x_pairs)
    mvc = np.where(np.isfinite(mvc), mvc, 1e12)

    def u_max(i: int, x: float) -> float:
        m = moving[i]
        return float(np.min(hi0[i, m] + hi1[i, m] * x)) if m.any() else np.inf

    def u_min(i: int, x: float) -> float:
        m = moving[i]
        return float(np.max(lo0[i, m] + lo1[i, m] * x)) if m.any() else -np.inf

    n = len(s)
    backward = np.empty(n)
    backward[-1] = 0.0
    for i in range(n - 2, -1, -1):
        x_next = backward[i + 1]
        backward[i] = min(mvc[i], max(0.0, x_next - 2.0 * ds[i] * u_min(i + 1, x_next)))
    limit = np.minimum(mvc, backward)
    forward = np.empty(n)
    forward[0] = 0.0
    for i in range(n - 1):
        forward[i + 1] = min(limit[i + 1], max(0.0, forward[i] + 2.0 * ds[i] * u_max(i, forward[i])))
    speed = np.sqrt(forward)
    return float(np.sum(2.0 * ds / np.maximum(speed[:-1] + speed[1:], 1e-300)))
