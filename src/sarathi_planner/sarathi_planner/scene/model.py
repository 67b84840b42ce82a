"""The planning scene's core types (pure Python): obstacles with shapes and poses, SI units.

A `Scene` is the robot's placement plus obstacles. Shapes follow
shape_msgs/SolidPrimitive conventions: a box has full side lengths (x, y, z); a
cylinder's axis is its local z, with radius and full height; a sphere has a
radius; a mesh has vertices (m, shape (n, 3)) and triangles (indices, shape (m, 3)).
Every pose is a 4x4 homogeneous transform from the shape's frame to the scene
(world) frame.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np


class ShapeKind(enum.Enum):
    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"
    MESH = "mesh"


@dataclasses.dataclass(frozen=True)
class Shape:
    """One piece of geometry, in its own frame.

    Attributes:
        kind: box, cylinder, sphere or mesh.
        dimensions: box (x, y, z) full lengths; cylinder (radius, height); sphere (radius,); m.
        vertices: mesh vertices, shape (n, 3), m (meshes only).
        triangles: mesh triangles as vertex indices, shape (m, 3) (meshes only).
    """

    kind: ShapeKind
    dimensions: tuple[float, ...] = ()
    vertices: np.ndarray | None = None
    triangles: np.ndarray | None = None

    @staticmethod
    def box(x: float, y: float, z: float) -> Shape:
        return Shape(ShapeKind.BOX, (float(x), float(y), float(z)))

    @staticmethod
    def cylinder(radius: float, height: float) -> Shape:
        return Shape(ShapeKind.CYLINDER, (float(radius), float(height)))

    @staticmethod
    def sphere(radius: float) -> Shape:
        return Shape(ShapeKind.SPHERE, (float(radius),))

    @staticmethod
    def mesh(vertices: np.ndarray, triangles: np.ndarray) -> Shape:
        return Shape(ShapeKind.MESH, (), np.asarray(vertices, dtype=float), np.asarray(triangles, dtype=np.int64))


@dataclasses.dataclass(frozen=True)
class Part:
    """A shape placed in the scene: `pose` is the 4x4 transform shape frame -> world."""

    shape: Shape
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A named obstacle made of parts. `check_collision` False: shown, never checked
    (an Inventor shape without ``DEF __triangulate__``)."""

    id: str
    parts: tuple[Part, ...]
    check_collision: bool = True
    source: str = ""  # file (and line) it came from, for messages


@dataclasses.dataclass(frozen=True)
class Scene:
    """Obstacles and where the robot stands.

    Attributes:
        obstacles: by id, in insertion order.
        robot_pose: 4x4 transform robot base -> world (an Inventor ``mpkRobot`` translation).
        robot_file: the robot file the scene names, if any (informative).
        revision: increases with every change.
    """

    obstacles: tuple[Obstacle, ...] = ()
    robot_pose: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(4))
    robot_file: str = ""
    revision: int = 0

    def obstacle(self, obstacle_id: str) -> Obstacle | None:
        return next((o for o in self.obstacles if o.id == obstacle_id), None)

    def with_obstacle(self, obstacle: Obstacle) -> Scene:
        """A new scene with `obstacle` added, or replacing the one with its id."""
        kept = tuple(o for o in self.obstacles if o.id != obstacle.id)
        return dataclasses.replace(self, obstacles=kept + (obstacle,), revision=self.revision + 1)

    def without(self, obstacle_id: str) -> Scene:
        kept = tuple(o for o in self.obstacles if o.id != obstacle_id)
        return dataclasses.replace(self, obstacles=kept, revision=self.revision + 1)
