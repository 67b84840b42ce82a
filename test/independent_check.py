"""An independent exact collision check for system tests: python-fcl on the URDF's own
collision elements (parsed here) and the appendix B obstacles typed in from the thesis.

It shares no code with Sarathi's checker or scene loaders; link placements come from
Pinocchio's FK of the URDF (whose agreement with the DH model is tested elsewhere).
The robot base stands on the table, so the base link is not checked against it.
"""

from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ElementTree

import fcl
import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[1]
URDF = ROOT / "src" / "sarathi_robot_kuka" / "urdf" / "kr5_sixx_r850_sdh.urdf"


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(r, p, y)


def _origin(element) -> np.ndarray:
    origin = element.find("origin")
    m = np.eye(4)
    if origin is not None:
        m[:3, :3] = _rpy(*map(float, origin.get("rpy", "0 0 0").split()))
        m[:3, 3] = list(map(float, origin.get("xyz", "0 0 0").split()))
    return m


def _transform(m: np.ndarray) -> fcl.Transform:
    return fcl.Transform(m[:3, :3], m[:3, 3])


class FclScene:
    def __init__(
        self,
        obstacles: list[tuple[fcl.CollisionGeometry, np.ndarray]],
        robot_pose: np.ndarray,
        hand: np.ndarray | None = None,
    ) -> None:
        self.model = pin.buildModelFromUrdf(str(URDF), mimic=True)
        self.data = self.model.createData()
        self.robot_pose = robot_pose
        self.hand = np.zeros(self.model.nq - 6) if hand is None else hand
        self.links = []  # (frame id, fcl object, offset)
        for link in ElementTree.parse(URDF).getroot().findall("link"):
            if link.get("name") == "base_link":
                continue
            for collision in link.findall("collision"):
                geometry = collision.find("geometry")[0]
                if geometry.tag == "box":
                    shape = fcl.Box(*map(float, geometry.get("size").split()))
                elif geometry.tag == "cylinder":
                    shape = fcl.Cylinder(float(geometry.get("radius")), float(geometry.get("length")))
                elif geometry.tag == "sphere":
                    shape = fcl.Sphere(float(geometry.get("radius")))
                else:
                    raise ValueError(f"independent check: unsupported geometry {geometry.tag}")
                self.links.append(
                    (self.model.getFrameId(link.get("name")), fcl.CollisionObject(shape), _origin(collision))
                )
        self.obstacles = [fcl.CollisionObject(shape, _transform(pose)) for shape, pose in obstacles]

    @classmethod
    def appendix_b(cls, boxes=()) -> FclScene:
        """The appendix B scene, and cubes `boxes`: (side m, centre xyz m in the world), axis-aligned."""
        cylinder = np.eye(4)  # Inventor: Rotation 1 0 0 -1.57 of a y-axis cylinder
        cylinder[:3, :3] = _rpy(-1.57, 0, 0) @ _rpy(-math.pi / 2, 0, 0)
        cylinder[:3, 3] = [0.15, 0.15, 0.5]
        box, table, base = np.eye(4), np.eye(4), np.eye(4)
        box[:3, 3] = [0.15, 0.15, 0.06]
        table[:3, 3] = [0.0, 0.0, -0.005]
        base[:3, 3] = [-0.1, 0.085, 0.0]
        extra = []
        for side, centre in boxes:
            pose = np.eye(4)
            pose[:3, 3] = centre
            extra.append((fcl.Box(side, side, side), pose))
        return cls(
            [
                (fcl.Box(0.12, 0.12, 0.12), box),
                (fcl.Cylinder(0.12, 0.2), cylinder),
                (fcl.Box(1.2, 1.2, 0.01), table),
                *extra,
            ],
            base,
        )

    def in_collision(self, q_active: np.ndarray) -> bool:
        q = np.concatenate([q_active, self.hand])
        pin.framesForwardKinematics(self.model, self.data, q)
        request = fcl.CollisionRequest()
        for frame, obj, offset in self.links:
            obj.setTransform(_transform(self.robot_pose @ self.data.oMf[frame].homogeneous @ offset))
            for obstacle in self.obstacles:
                if fcl.collide(obj, obstacle, request, fcl.CollisionResult()):
                    return True
        return False
