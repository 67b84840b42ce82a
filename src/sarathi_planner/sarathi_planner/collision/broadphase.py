"""Vectorised, conservative collision bounds for many configurations at once. Pure numpy.

For a pair of convex solids A and B and any unit direction n,

    dist(A, B) >= min_{y in A} n.y - max_{x in B} n.x = n.c_A - s_A(n) - h_B(n),

where s_A is A's support function about its centre. With n the outward normal of B
at the point x of B nearest to a point of A, h_B(n) = n.x, so the bound needs only a
point projection onto B and A's support function, both closed forms for the
`geometry.Solid` shapes (box (+) disc (+) ball). Every value computed here is such a
*lower bound* of the true distance (never larger, up to rounding far below the
margins): a positive bound proves the pair apart. A pair is proven *in collision*
when a point of A lies strictly inside B — A's centre, its support point towards B,
or a point of the segment between them (the segment lies in A, A being convex) —
only for solids whose shape is the real geometry.

The stages (`first_bound`, `refine`, `segment_hits`; run as a cascade by
`batch.BatchBounds.pair_stage`) start from A's centre projected onto B and then
refine the direction once (A's support point towards B, projected onto B again: one
step of an alternating projection towards the closest pair).

Arrays hold the three coordinates first: points (3, M), axes (3 axes, 3 coords, M);
shape constants are per entry: half extents (3, M), radii (M,).
"""

from __future__ import annotations

import dataclasses

import numpy as np

#: a point must be this far inside a solid to prove a collision, m
INSIDE_MARGIN_M = 2e-5
#: a bound must exceed this to prove a pair apart, m (covers coal's 1e-6 tolerance
#: and the batched kinematics' float32 trigonometry, under 2e-6 m)
APART_MARGIN_M = 2e-5
_TINY = 1e-12


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _local(axes: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Coordinates of vector ``v`` (3, M) along ``axes`` (3, 3, M)."""
    return np.stack([_dot(axes[0], v), _dot(axes[1], v), _dot(axes[2], v)])


def _world(axes: np.ndarray, v: np.ndarray) -> np.ndarray:
    return axes[0] * v[0] + axes[1] * v[1] + axes[2] * v[2]


@dataclasses.dataclass
class Shapes:
    """Shape constants per entry: half extents (3, M), disc and round radii (M,), solid (M,)."""

    half: np.ndarray
    disc: np.ndarray
    rounding: np.ndarray
    solid: np.ndarray

    @staticmethod
    def of(solids: list) -> Shapes:
        return Shapes(
            np.array([s.half_extents for s in solids], dtype=float).T.copy(),
            np.array([s.disc_radius for s in solids], dtype=float),
            np.array([s.round_radius for s in solids], dtype=float),
            np.array([s.solid for s in solids], dtype=bool),
        )

    def take(self, index: np.ndarray) -> Shapes:
        return Shapes(self.half[:, index], self.disc[index], self.rounding[index], self.solid[index])


@dataclasses.dataclass
class Side:
    """One side of many pair entries: centres (3, M), axes (3, 3, M), shapes."""

    centre: np.ndarray
    axes: np.ndarray
    shape: Shapes

    def take(self, index: np.ndarray) -> Side:
        return Side(self.centre[:, index], self.axes[:, :, index], self.shape.take(index))


def support(axes: np.ndarray, shape: Shapes, n: np.ndarray) -> np.ndarray:
    """s(n) = max over the solid of n.(y - centre), for unit n (3, M)."""
    a0, a1, a2 = _dot(axes[0], n), _dot(axes[1], n), _dot(axes[2], n)
    half = shape.half
    value = half[0] * np.abs(a0) + half[1] * np.abs(a1) + half[2] * np.abs(a2) + shape.rounding
    # the disc: |n - (a2.n) a2|, taken as a norm — sqrt(1 - (a2.n)^2) would magnify the
    # axes' rounding (1e-7) to 1e-4 relative when n is nearly along a2
    perp = n - a2 * axes[2]
    value += shape.disc * np.sqrt(_dot(perp, perp))
    return value


def support_point(side: Side, n: np.ndarray) -> np.ndarray:
    """A point of the solid furthest along unit ``n`` (one of them, on a flat face)."""
    axes, shape = side.axes, side.shape
    a0, a1, a2 = _dot(axes[0], n), _dot(axes[1], n), _dot(axes[2], n)
    half = shape.half
    point = side.centre + axes[0] * (np.sign(a0) * half[0]) + axes[1] * (np.sign(a1) * half[1])
    point += axes[2] * (np.sign(a2) * half[2]) + shape.rounding * n
    planar = n - a2 * axes[2]
    norm = np.sqrt(_dot(planar, planar))
    return point + planar * (shape.disc / np.maximum(norm, _TINY))


def project(local: np.ndarray, shape: Shapes) -> tuple[np.ndarray, np.ndarray]:
    """Offset from the nearest point of the core (box (+) disc) to points given in the
    solid's coordinates (3, M), and the distance to the core."""
    half = shape.half
    offset = local - np.minimum(np.maximum(local, -half), half)
    planar = np.sqrt(offset[0] * offset[0] + offset[1] * offset[1])
    shrink = np.maximum(planar - shape.disc, 0.0) / np.maximum(planar, _TINY)
    offset[0] *= shrink
    offset[1] *= shrink
    return offset, np.sqrt(_dot(offset, offset))


def inside(local: np.ndarray, shape: Shapes, core: np.ndarray, margin: float) -> np.ndarray:
    """True where a point (solid coordinates, (3, M)) is more than ``margin`` inside the
    solid; ``core`` is its distance to the core (from `project`)."""
    excess = np.abs(local) - shape.half
    out0, out1 = np.maximum(excess[0], 0.0), np.maximum(excess[1], 0.0)
    planar_out = np.sqrt(out0 * out0 + out1 * out1)
    planar = np.where(planar_out > 0.0, planar_out, np.maximum(excess[0], excess[1])) - shape.disc
    return (np.maximum(planar, excess[2]) < -margin) | (core < shape.rounding - margin)


def first_bound(a: Side, b: Side) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bound from A's centre projected onto B.

    Returns (lower, colliding, n, centre_local): the lower bound (-inf where the centre
    is in B's core), proof of collision (A's centre strictly inside B), the direction
    used (unit, B towards A) and A's centre in B's coordinates.
    """
    local = _local(b.axes, a.centre - b.centre)
    offset, core = project(local, b.shape)
    colliding = a.shape.solid & b.shape.solid & inside(local, b.shape, core, INSIDE_MARGIN_M)
    ok = core > _TINY
    n = _world(b.axes, offset / np.maximum(core, _TINY))
    lower = np.where(ok, core - b.shape.rounding - support(a.axes, a.shape, n), -np.inf)
    return lower, colliding, n, local


def refine(a: Side, b: Side, n: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One refinement: A's deepest point towards B, its nearest point on B, the bound along
    that normal. Returns (lower, colliding, deepest point in B's coordinates)."""
    deepest = support_point(a, -n)
    local = _local(b.axes, deepest - b.centre)
    offset, core = project(local, b.shape)
    colliding = a.shape.solid & b.shape.solid & inside(local, b.shape, core, INSIDE_MARGIN_M)
    ok = core > _TINY
    n2 = _world(b.axes, offset / np.maximum(core, _TINY))
    nearest = b.centre + _world(b.axes, local - offset)  # on B's core
    lower = _dot(n2, a.centre - nearest) - b.shape.rounding - support(a.axes, a.shape, n2)
    return np.where(ok, lower, -np.inf), colliding, local


def segment_hits(start: np.ndarray, end: np.ndarray, shape: Shapes, margin: float) -> np.ndarray:
    """True where the segment start-end (solid coordinates, (3, M)) passes more than
    ``margin`` inside the solid. Exact for boxes, cylinders and spheres (each shrunk by the
    margin); False for other shapes."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        step = end - start
        shrunk = np.maximum(shape.half - margin, 0.0)
        disc, rounding = shape.disc, shape.rounding
        is_box = (disc <= 0.0) & (rounding <= 0.0)
        low = np.zeros(start.shape[1:])
        high = np.ones_like(low)
        for i in range(3):
            slab = is_box if i < 2 else np.ones_like(is_box)  # a cylinder: only its axis is a slab
            flat = np.abs(step[i]) < _TINY
            within = np.abs(start[i]) < shrunk[i]
            t1 = (-shrunk[i] - start[i]) / step[i]
            t2 = (shrunk[i] - start[i]) / step[i]
            enter = np.where(flat, np.where(within, -np.inf, np.inf), np.minimum(t1, t2))
            leave = np.where(flat, np.where(within, np.inf, -np.inf), np.maximum(t1, t2))
            low = np.where(slab, np.maximum(low, enter), low)
            high = np.where(slab, np.minimum(high, leave), high)
        hit_box = low < high
        # a cylinder: the radial distance on [low, high]; a sphere: the distance on [0, 1]
        sphere = rounding > 0.0
        z = np.where(sphere, 1.0, 0.0)
        qa = step[0] ** 2 + step[1] ** 2 + z * step[2] ** 2
        qb = start[0] * step[0] + start[1] * step[1] + z * start[2] * step[2]
        qc = start[0] ** 2 + start[1] ** 2 + z * start[2] ** 2
        lo = np.where(sphere, 0.0, np.maximum(low, 0.0))
        hi = np.where(sphere, 1.0, np.minimum(high, 1.0))
        t = np.minimum(np.maximum(-qb / np.maximum(qa, _TINY), lo), hi)
        closest = qc + t * (2.0 * qb + t * qa)
        radius = np.where(sphere, rounding, disc) - margin
        hit_round = (lo < hi) & (radius > 0.0) & (closest < radius * radius)
        flat_sides = (shape.half[0] <= 0.0) & (shape.half[1] <= 0.0)
        is_cylinder = (disc > 0.0) & ~sphere & flat_sides
        is_sphere = sphere & (disc <= 0.0) & flat_sides & (shape.half[2] <= 0.0)
        return np.where(is_box, hit_box, (is_cylinder | is_sphere) & hit_round)
