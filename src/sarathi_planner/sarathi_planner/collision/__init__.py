"""Collision checking for the path planner (pure Python): `CollisionChecker`.

Modules: `checker` (the API), `geometry` (URDF + scene geometry, batched kinematics),
`pairs` (which pairs are tested), `broadphase` and `batch` (vectorised conservative
bounds), `reference` (an independent python-fcl check, the baseline and test oracle).
"""

from sarathi_planner.collision.checker import Certificate, CheckCounters, CheckerOptions, CollisionChecker
from sarathi_planner.collision.pairs import DisabledPair

__all__ = ["Certificate", "CheckCounters", "CheckerOptions", "CollisionChecker", "DisabledPair"]
