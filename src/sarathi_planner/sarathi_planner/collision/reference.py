"""An independent per-state collision check with python-fcl: the baseline and test oracle.

Wired the way a user would by hand: Pinocchio places the URDF's collision geometry
for a configuration, each piece is an fcl object (boxes, cylinders, spheres; a mesh
as an fcl BVH), and every tested pair is one ``fcl.collide`` call. It shares no
code with the checker's exact test (coal) or broad phases, only the geometry and
the list of tested pairs.
"""

from __future__ import annotations

import fcl
import numpy as np
import pinocchio as pin

from sarathi_planner.collision.checker import CollisionChecker


def _fcl_geometry(geometry: object) -> object:
    import coal

    if isinstance(geometry, coal.Box):
        return fcl.Box(*(2.0 * np.asarray(geometry.halfSide, dtype=float)))
    if isinstance(geometry, coal.Cylinder):
        return fcl.Cylinder(float(geometry.radius), 2.0 * float(geometry.halfLength))
    if isinstance(geometry, coal.Sphere):
        return fcl.Sphere(float(geometry.radius))
    if isinstance(geometry, coal.Capsule):
        return fcl.Capsule(float(geometry.radius), 2.0 * float(geometry.halfLength))
    if isinstance(geometry, coal.BVHModelBase):
        vertices = np.array(geometry.vertices(), dtype=float)
        triangles = np.array(
            [[geometry.tri_indices(i)[k] for k in range(3)] for i in range(geometry.num_tris)], dtype=np.int64
        )
        mesh = fcl.BVHModel()
        mesh.beginModel(len(vertices), len(triangles))
        mesh.addSubModel(vertices, triangles)
        mesh.endModel()
        return mesh
    raise TypeError(f"no fcl equivalent for {type(geometry).__name__}")


class FclReference:
    """Per-state python-fcl check of the same geometry and pairs as ``checker``."""

    def __init__(self, checker: CollisionChecker) -> None:
        robot = checker.robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.geometry = robot.geometry_model
        self.geometry_data = pin.GeometryData(self.geometry)
        self.objects = [
            fcl.CollisionObject(_fcl_geometry(obj.geometry), fcl.Transform()) for obj in self.geometry.geometryObjects
        ]
        names = {obj.name: k for k, obj in enumerate(self.geometry.geometryObjects)}
        self.pairs = [(names[a], names[b]) for a, b in checker.tested_solid_pairs]
        self.owners = checker.tested_pairs
        self.q = np.array(robot.q_held)
        self.index = robot.active_q_indices
        self.request = fcl.CollisionRequest()

    def _place(self, q_active: np.ndarray) -> None:
        self.q[self.index] = q_active
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data, self.q)
        for obj, placement in zip(self.objects, self.geometry_data.oMg):
            obj.setTransform(fcl.Transform(placement.rotation, placement.translation))

    def is_valid(self, q_active: np.ndarray) -> bool:
        """True if no tested pair collides (stops at the first collision)."""
        self._place(q_active)
        objects, request = self.objects, self.request
        for i, j in self.pairs:
            if fcl.collide(objects[i], objects[j], request, fcl.CollisionResult()):
                return False
        return True

    def collisions(self, q_active: np.ndarray) -> list[tuple[str, str]]:
        """Every tested pair in contact, as (link, link or obstacle id), each once."""
        self._place(q_active)
        found: list[tuple[str, str]] = []
        for (i, j), name in zip(self.pairs, self.owners):
            if fcl.collide(self.objects[i], self.objects[j], self.request, fcl.CollisionResult()) and name not in found:
                found.append(name)
        return found
