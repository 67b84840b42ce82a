"""The vectorised broad phase: many configurations classified in a few numpy calls.

For a block of configurations (`BatchBounds.classify`):

1. batched forward kinematics of the rigid groups (`RobotModel.frames`) and, by
   one matrix product per group, the centre and axes of every moving solid;
2. *clusters*: each moving group within a bounding sphere, each static solid (an
   obstacle, the base) alone. A cluster pair whose bound (sphere to sphere, or the
   sphere centre's exact distance to the static solid less the radius) is positive
   is apart, and so are all the tested pairs it holds;
3. the tested pairs of the remaining (configuration, cluster pair) entries, with
   each moving solid's own bounding sphere;
4. the remaining (configuration, pair) entries through the cascade of
   `broadphase` stages: the first bound, one refinement, the segment witness — one
   way round (a solid against an obstacle; a downstream link against an upstream
   one), then, for what is still open, the other way round.

A configuration is FREE when every tested pair is proven apart, COLLIDING when one
pair is proven in collision, UNKNOWN otherwise (the caller checks it exactly). Every
proof is conservative: the bounds never exceed the true distance.
"""

from __future__ import annotations

import numpy as np

from sarathi_planner.collision import broadphase as bp
from sarathi_planner.collision.geometry import FRAME_ROWS, RobotModel

FREE, COLLIDING, UNKNOWN = 0, 1, 2
_MARGIN = bp.APART_MARGIN_M
#: bounding spheres closer than this fraction (squared) of their reach overlap deeply:
#: those entries are tried first
_DEEP = 0.3


def _hull_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """A small sphere around points (k, 3): the bounding box's centre, then moved towards
    the farthest point while that shrinks the radius."""
    centre = (points.min(axis=0) + points.max(axis=0)) / 2.0
    radius = float(np.max(np.linalg.norm(points - centre, axis=1)))
    for _ in range(50):
        far = points[np.argmax(np.linalg.norm(points - centre, axis=1))]
        trial = centre + 0.02 * (far - centre)
        trial_radius = float(np.max(np.linalg.norm(points - trial, axis=1)))
        if trial_radius >= radius:
            break
        centre, radius = trial, trial_radius
    return centre, radius


def _centre_rows(centre: np.ndarray, frame: np.ndarray | None = None) -> np.ndarray:
    """3x13 rows giving a point fixed in a group frame, in the base frame (or in ``frame``)."""
    rows = np.zeros((3, FRAME_ROWS))
    for i in range(3):
        rows[i, 3 * i : 3 * i + 3] = centre
        rows[i, 9 + i] = 1.0
    if frame is not None:
        inv = np.linalg.inv(frame)
        rows = inv[:3, :3] @ rows
        rows[:, 12] += inv[:3, 3]
    return rows


class BatchBounds:
    """Precomputed matrices of the broad phase for one robot, scene and pair list.

    Args:
        robot: the geometry.
        pairs: the tested pairs, solid indices (robot solid first).
    """

    def __init__(self, robot: RobotModel, pairs: list[tuple[int, int]]) -> None:
        self.robot = robot
        solids = robot.solids
        moving = sorted((i for i, s in enumerate(solids) if s.group > 0), key=lambda i: solids[i].group)
        static = [i for i, s in enumerate(solids) if s.group == 0]
        #: slot (row of the feature array) of each solid: moving ones by group, then static ones
        self.order = moving + static
        self.slot = {s: k for k, s in enumerate(self.order)}
        self.moving_count = len(moving)
        ordered = [solids[i] for i in self.order]
        self.shapes = bp.Shapes.of(ordered)
        self.radius = np.array([s.bounding_radius for s in ordered])

        # ---- clusters: moving groups (spheres) and static solids
        groups = sorted({solids[i].group for i in moving})
        self.group_centre = np.zeros((robot.groups, 3))
        self.group_radius = np.zeros(robot.groups)
        self.group_features: list[tuple[int, int, int, np.ndarray]] = []  # (group, first slot, count, rows)
        #: per slot: its group, and the 12x13 rows giving its centre and axes from the group frame
        self.slot_group = np.array([s.group for s in ordered], dtype=np.int64)
        self.slot_rows = np.stack([robot.feature_rows(s) for s in ordered])
        for g in groups:
            members = [i for i in moving if solids[i].group == g]
            points = np.concatenate([solids[i].points() for i in members])
            centre, radius = _hull_sphere(points)
            self.group_centre[g] = centre
            self.group_radius[g] = radius + max(solids[i].round_radius for i in members)
            rows = np.concatenate([robot.feature_rows(solids[i]) for i in members])
            self.group_features.append((g, self.slot[members[0]], len(members), rows))
        static_slots = list(range(self.moving_count, len(self.order)))
        self.static_count = len(static_slots)
        # per group: its sphere's centre in the base frame (3 rows), then in every static solid's frame
        self.sphere_rows = {}
        for g in groups:
            blocks = [_centre_rows(self.group_centre[g])]
            for k in static_slots:
                solid = ordered[k]
                frame = np.eye(4)
                frame[:3, :3], frame[:3, 3] = solid.axes, solid.centre
                blocks.append(_centre_rows(self.group_centre[g], frame))
            self.sphere_rows[g] = np.concatenate(blocks)
        identity = np.zeros(FRAME_ROWS)
        identity[[0, 4, 8, 12]] = 1.0
        self.static_features = (
            np.stack([robot.feature_rows(s) @ identity for s in ordered[self.moving_count :]]) if static else None
        )

        # ---- tested pairs, oriented: A moving; B static, or the upstream solid of a self pair
        self.pairs = list(pairs)
        pa, pb = [], []
        for i, j in pairs:
            si, sj = self.slot[i], self.slot[j]
            if solids[i].group == 0:  # a static robot solid against a moving one
                si, sj = sj, si
            elif solids[j].group > 0 and solids[j].group > solids[i].group:
                si, sj = sj, si  # the downstream solid is A
            pa.append(si)
            pb.append(sj)
        self.pair_a = np.array(pa, dtype=np.int64)
        self.pair_b = np.array(pb, dtype=np.int64)
        self.pair_static = self.pair_b >= self.moving_count
        group_of_slot = np.array([s.group for s in ordered])

        # cluster pairs: (group of A, -1 - static index) or (group of A, group of B)
        def cluster(slot: int) -> int:
            return int(group_of_slot[slot]) if slot < self.moving_count else -1 - (slot - self.moving_count)

        by_cluster: dict[tuple[int, int], list[int]] = {}
        for k in range(len(pairs)):
            by_cluster.setdefault((cluster(pa[k]), cluster(pb[k])), []).append(k)
        keys = sorted(by_cluster, key=lambda key: (key[1] >= 0, key))  # moving-static first
        self.cluster_pairs = keys
        self.cp_pairs = (
            np.concatenate([np.array(by_cluster[k], dtype=np.int64) for k in keys]) if keys else np.zeros(0, np.int64)
        )
        self.cp_count = np.array([len(by_cluster[k]) for k in keys], dtype=np.int64)
        self.cp_start = np.concatenate([[0], np.cumsum(self.cp_count)[:-1]]).astype(np.int64)
        ms = [(a, -1 - b) for a, b in keys if b < 0]
        mm = [(a, b) for a, b in keys if b >= 0]
        self.ms_count = len(ms)
        self.ms_group = np.array([a for a, _ in ms], dtype=np.int64)
        self.ms_static = np.array([s for _, s in ms], dtype=np.int64)
        self.ms_shape = self.shapes.take(self.moving_count + self.ms_static)
        self.ms_radius = self.group_radius[self.ms_group]
        self.mm_a = np.array([a for a, _ in mm], dtype=np.int64)
        self.mm_b = np.array([b for _, b in mm], dtype=np.int64)
        reach = self.group_radius[self.mm_a] + self.group_radius[self.mm_b] + _MARGIN
        self.mm_reach2 = (reach * reach)[:, None]

    # ------------------------------------------------------------------ stages

    def features(self, frames: np.ndarray) -> np.ndarray:
        """Centre and axes of every solid in the base frame, shape (N, slots, 12)
        (configuration-major). For tests; the stages compute only what they need."""
        n = frames.shape[2]
        feats = np.empty((n, len(self.order), 12))
        for g, first, count, rows in self.group_features:
            feats[:, first : first + count] = np.dot(frames[g].T, rows.T).reshape(n, count, 12)
        if self.static_features is not None:
            feats[:, self.moving_count :] = self.static_features
        return feats

    def centres(self, frames: np.ndarray) -> np.ndarray:
        """Centre of every solid in the base frame, shape (N, slots, 3)."""
        n = frames.shape[2]
        out = np.empty((n, len(self.order), 3))
        for g, first, count, rows in self.group_features:
            centre_rows = rows.reshape(count, 12, -1)[:, 0:3].reshape(3 * count, -1)
            out[:, first : first + count] = np.dot(frames[g].T, centre_rows.T).reshape(n, count, 3)
        if self.static_features is not None:
            out[:, self.moving_count :] = self.static_features[:, 0:3]
        return out

    def cluster_near(self, frames: np.ndarray) -> np.ndarray:
        """(cluster pairs, N): True where the cluster bound does not prove the pair apart."""
        n = frames.shape[2]
        groups = self.robot.groups
        spheres = np.zeros((groups, 3 * (1 + self.static_count), n))
        for g, rows in self.sphere_rows.items():
            np.dot(rows, frames[g], out=spheres[g])
        near = np.empty((len(self.cluster_pairs), n), dtype=bool)
        if self.ms_count:
            # the sphere centre in the static solid's frame: rows 3 (1 + s) .. 3 (1 + s) + 2
            block = spheres.reshape(groups, 1 + self.static_count, 3, n)[self.ms_group, 1 + self.ms_static]
            local = block.transpose(1, 0, 2)  # (3, CP, N)
            shape = self.ms_shape
            excess = np.maximum(np.abs(local) - shape.half[:, :, None], 0.0)
            planar = np.maximum(np.sqrt(excess[0] * excess[0] + excess[1] * excess[1]) - shape.disc[:, None], 0.0)
            reach = (self.ms_radius + shape.rounding + _MARGIN)[:, None]
            near[: self.ms_count] = planar * planar + excess[2] * excess[2] <= reach * reach
        if len(self.mm_a):
            diff = spheres[self.mm_a, 0:3] - spheres[self.mm_b, 0:3]
            near[self.ms_count :] = np.einsum("cin,cin->cn", diff, diff) <= self.mm_reach2
        return near

    def entries(self, near: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(pair index, configuration) of every tested pair in a near cluster pair."""
        cp, config = np.nonzero(near)
        counts = self.cp_count[cp]
        total = int(counts.sum())
        if total == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        ends = np.cumsum(counts)
        offsets = np.arange(total) - np.repeat(ends - counts, counts)
        pair = self.cp_pairs[np.repeat(self.cp_start[cp], counts) + offsets]
        return pair, np.repeat(config, counts)

    def _static(self) -> np.ndarray:
        """`static_features`, for a stage that reached a static slot (which there is then)."""
        if self.static_features is None:
            raise RuntimeError("a static slot in a scene without static solids (a bug in the pair tables)")
        return self.static_features

    @staticmethod
    def _gather(feats: np.ndarray, slots: np.ndarray, config: np.ndarray) -> np.ndarray:
        """Rows of (slot, configuration) entries of a (N, slots, k) array, shape (k, M)."""
        flat = feats.reshape(-1, feats.shape[2])
        return np.ascontiguousarray(flat[config * feats.shape[1] + slots].T)

    def sphere_stage(self, centres: np.ndarray, pair: np.ndarray, config: np.ndarray) -> np.ndarray:
        """Per entry, (distance / reach)^2 of A's bounding sphere against B (B's sphere, or
        the static B itself): above 1 where the entry is proven apart, near 0 where the
        spheres overlap deeply; ``centres`` from `centres`."""
        a, b = self.pair_a[pair], self.pair_b[pair]
        ca = self._gather(centres, a, config)
        reach = self.radius[a] + _MARGIN
        gap = np.empty(len(pair))
        static = self.pair_static[pair]
        if static.any():
            # exact distance from A's centre to B's core, in B's (constant) frame
            index = np.flatnonzero(static)
            bs = b[index]
            fb = self._static()[bs - self.moving_count]  # (M, 12)
            d = ca[:, index] - fb[:, 0:3].T
            axes = fb[:, 3:12].reshape(-1, 3, 3).transpose(1, 2, 0)
            local = bp._local(axes, d)
            shape = self.shapes.take(bs)
            excess = np.maximum(np.abs(local) - shape.half, 0.0)
            planar = np.maximum(np.sqrt(excess[0] * excess[0] + excess[1] * excess[1]) - shape.disc, 0.0)
            r = reach[index] + shape.rounding
            gap[index] = (planar * planar + excess[2] * excess[2]) / (r * r)
        moving = ~static
        if moving.any():
            index = np.flatnonzero(moving)
            cb = self._gather(centres, b[index], config[index])
            d = ca[:, index] - cb
            r = reach[index] + self.radius[b[index]]
            gap[index] = bp._dot(d, d) / (r * r)
        return gap

    def side(self, frames: np.ndarray, slots: np.ndarray, config: np.ndarray) -> bp.Side:
        """Centres and axes of (slot, configuration) entries, computed for those only (one
        matrix product per solid)."""
        f = np.empty((12, len(slots)))
        order = np.argsort(slots, kind="stable")
        cuts = np.flatnonzero(np.diff(slots[order])) + 1
        for chunk in np.split(order, cuts):
            slot = int(slots[chunk[0]])
            if slot >= self.moving_count:
                f[:, chunk] = self._static()[slot - self.moving_count][:, None]
            else:
                f[:, chunk] = np.dot(self.slot_rows[slot], frames[self.slot_group[slot]][:, config[chunk]])
        return bp.Side(f[0:3], f[3:12].reshape(3, 3, -1), self.shapes.take(slots))

    def pair_stage(self, frames: np.ndarray, pair: np.ndarray, config: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower bound and collision proof of each entry, through the cascade (module doc);
        ``frames`` from `RobotModel.frames`."""
        a = self.side(frames, self.pair_a[pair], config)
        b = self.side(frames, self.pair_b[pair], config)
        lower, hit, n, centre_local = bp.first_bound(a, b)
        # the refinement on every entry: cheaper than compacting the half it is needed for
        low, col, deepest_local = bp.refine(a, b, n)
        lower = np.maximum(lower, low)
        hit |= col
        open_ = np.flatnonzero((lower <= _MARGIN) & ~hit)
        if len(open_):
            # the segment witness, where the pair may overlap
            solid = a.shape.solid[open_] & b.shape.solid[open_]
            col = solid & bp.segment_hits(
                centre_local[:, open_], deepest_local[:, open_], b.shape.take(open_), bp.INSIDE_MARGIN_M
            )
            hit[open_] |= col
            open_ = open_[~col]
        if len(open_):
            # the other way round, for what is still open
            p, q = b.take(open_), a.take(open_)
            low, col, n, centre_local = bp.first_bound(p, q)
            low2, col2, deepest_local = bp.refine(p, q, n)
            col |= col2 | (p.shape.solid & q.shape.solid & bp.segment_hits(
                centre_local, deepest_local, q.shape, bp.INSIDE_MARGIN_M))  # fmt: skip
            lower[open_] = np.maximum(lower[open_], np.maximum(low, low2))
            hit[open_] |= col
        return lower, hit

    # ------------------------------------------------------------------ classify

    def classify(self, q_active: np.ndarray) -> np.ndarray:
        """FREE / COLLIDING / UNKNOWN for each configuration, shape (N,) int8."""
        q = np.asarray(q_active, dtype=float)
        n = len(q)
        codes = np.full(n, FREE, dtype=np.int8)
        if n == 0 or not self.pairs:
            return codes
        frames = self.robot.frames(q)
        near = self.cluster_near(frames)
        pair, config = self.entries(near)
        if len(pair) == 0:
            return codes
        gap = self.sphere_stage(self.centres(frames), pair, config)
        keep = gap <= 1.0
        pair, config, gap = pair[keep], config[keep], gap[keep]
        if len(pair) == 0:
            return codes
        # first the entries whose spheres overlap deeply (the likely collisions); then the
        # rest, only for configurations not yet proven in collision
        deep = gap < _DEEP
        for part in (deep, ~deep):
            if part is not deep:
                part &= codes[config] != COLLIDING
            if not part.any():
                continue
            lower, hit = self.pair_stage(frames, pair[part], config[part])
            chosen = config[part]
            unknown = chosen[lower <= _MARGIN]
            codes[unknown[codes[unknown] != COLLIDING]] = UNKNOWN
            codes[chosen[hit]] = COLLIDING
        return codes
