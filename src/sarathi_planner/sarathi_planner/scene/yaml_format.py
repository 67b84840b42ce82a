"""Sarathi's YAML scene format (loader ``yaml``; files ``.yaml`` / ``.yml``).

A scene is the robot's placement and a list of obstacles. Lengths are in metres
(or millimetres with ``units: mm``), angles in radians.

```yaml
version: 1                      # optional; 1 is the only version
units: m                        # optional: m (default) or mm; every length in the file,
                                #   and mesh file coordinates, are in these units
description: appendix B scene   # optional, free text
robot:                          # optional; default: base at the world origin
  pose: {xyz: [-0.1, 0.085, 0.0], rpy: [0, 0, 0]}   # robot base -> world
  file: kuka.rob                # optional, informative
obstacles:
  - id: table                   # required, unique
    pose: {xyz: [0, 0, -0.005]} # obstacle -> world; xyz and rpy default to 0
    box: [1.2, 1.2, 0.01]       # full side lengths along x, y, z
  - id: cyl
    pose: {xyz: [0.15, 0.15, 0.5], rpy: [1.5708, 0, 0]}
    cylinder: {radius: 0.12, height: 0.2}    # axis along the local z, centred
  - id: ball
    pose: {xyz: [0.4, 0, 0.3]}
    sphere: {radius: 0.05}
  - id: part
    mesh: {file: part.stl, scale: 0.001}     # STL/OBJ/PLY via trimesh, relative to this
                                             #   file; scale: a number or [sx, sy, sz]
    check_collision: true       # optional, default true; false: shown, never checked
  - id: rack                    # several shapes: `parts`, each with a pose relative
    pose: {xyz: [0.6, 0, 0]}    #   to the obstacle's pose
    parts:
      - {box: [0.3, 0.8, 0.02], pose: {xyz: [0, 0, 0.3]}}
      - {box: [0.3, 0.8, 0.02], pose: {xyz: [0, 0, 0.6]}}
```

- ``pose``: ``xyz`` (3 numbers) and ``rpy`` (roll, pitch, yaw about the fixed x, y,
  z axes, as URDF: R = Rz(yaw) Ry(pitch) Rx(roll)).
- An obstacle has exactly one shape key (``box``, ``cylinder``, ``sphere``,
  ``mesh``) or a ``parts`` list whose entries each have one.
- A mesh may be given inline instead of by file: ``mesh: {vertices: [[x, y, z],
  ...], triangles: [[i, j, k], ...]}`` (what `dump_yaml` writes).

Validation is strict: an unknown key, a wrong type, a missing key, NaN or infinity,
a dimension that is not positive, a duplicate id or duplicate key, or a mesh file
that cannot be read is refused as a `SceneError` (INVALID_SCENE) with the YAML line
and column and a hint.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import pathlib
import re
from typing import Any, ClassVar

import numpy as np
import yaml

from sarathi_planner.scene.errors import SceneError, format_location
from sarathi_planner.scene.loaders import SceneLoader
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape, ShapeKind

logger = logging.getLogger(__name__)

UNITS_M = {"m": 1.0, "mm": 0.001}
SHAPE_KEYS = ("box", "cylinder", "sphere", "mesh")


# ------------------------------------------------------------------------------ poses


def pose_matrix(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 pose from a translation (m) and fixed-axis roll, pitch, yaw (rad), as URDF."""
    roll, pitch, yaw = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    pose = np.eye(4)
    pose[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    pose[:3, 3] = [float(v) for v in xyz]
    return pose


def xyz_rpy(pose: np.ndarray) -> tuple[list[float], list[float]]:
    """The translation and roll, pitch, yaw of a rigid 4x4 pose (inverse of `pose_matrix`).

    Raises:
        SceneError: the pose is not a rotation plus a translation (a mirror, a scale).
    """
    pose = np.asarray(pose, dtype=float)
    r = pose[:3, :3]
    if (
        pose.shape != (4, 4)
        or not np.allclose(r.T @ r, np.eye(3), atol=1e-9)
        or np.linalg.det(r) <= 0
        or not np.allclose(pose[3], [0, 0, 0, 1])
    ):
        raise SceneError(
            "this pose is not a rotation and a translation, so xyz/rpy cannot express it",
            hint="poses must be rigid transforms (orthonormal rotation, determinant +1)",
        )
    cos_pitch = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(-r[2, 0], cos_pitch)
    if cos_pitch > 1e-12:
        roll, yaw = math.atan2(r[2, 1], r[2, 2]), math.atan2(r[1, 0], r[0, 0])
    else:  # pitch at +-90 degrees: only roll - yaw is defined; yaw 0
        roll, yaw = math.atan2(-r[1, 2], r[1, 1]), 0.0
    return [float(v) + 0.0 for v in pose[:3, 3]], [roll + 0.0, pitch + 0.0, yaw + 0.0]  # no -0.0


# ------------------------------------------------------------------------------ reading


@dataclasses.dataclass(frozen=True)
class _Entry:
    key: yaml.Node
    value: yaml.Node


class _Reader:
    """Walks the composed YAML nodes, so that every value keeps its line and column."""

    def __init__(self, loader: yaml.SafeLoader, source: str, base_dir: pathlib.Path) -> None:
        self.loader = loader
        self.source = source
        self.base_dir = base_dir
        self.unit = 1.0

    def fail(self, node: yaml.Node, message: str, hint: str = "") -> SceneError:
        mark = node.start_mark
        return SceneError(message, hint, source=self.source, line=mark.line + 1, column=mark.column + 1)

    def where(self, node: yaml.Node) -> str:
        return format_location(self.source, node.start_mark.line + 1, node.start_mark.column + 1)

    def mapping(
        self, node: yaml.Node, what: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
    ) -> dict[str, _Entry]:
        if not isinstance(node, yaml.MappingNode):
            raise self.fail(
                node,
                f"{what} must be a mapping (key: value), not {self.kind(node)}",
                f"{what} takes the keys: {', '.join(allowed)}",
            )
        entries: dict[str, _Entry] = {}
        for key_node, value_node in node.value:
            key = self.scalar(key_node) if isinstance(key_node, yaml.ScalarNode) else None
            if not isinstance(key, str):
                raise self.fail(
                    key_node,
                    f"a key of {what} must be a name, not {self.kind(key_node)}",
                    f"{what} takes the keys: {', '.join(allowed)}",
                )
            if key in entries:
                raise self.fail(
                    key_node,
                    f"duplicate key '{key}' in {what} (first at {self.where(entries[key].key)})",
                    "give each key once",
                )
            if key not in allowed:
                raise self.fail(
                    key_node, f"unknown key '{key}' in {what}", f"{what} takes the keys: {', '.join(allowed)}"
                )
            entries[key] = _Entry(key_node, value_node)
        for key in required:
            if key not in entries:
                raise self.fail(node, f"{what} has no '{key}'", f"add '{key}:' to {what}")
        return entries

    def scalar(self, node: yaml.Node) -> Any:
        return self.loader.construct_object(node) if isinstance(node, yaml.ScalarNode) else node

    def kind(self, node: yaml.Node) -> str:
        if isinstance(node, yaml.MappingNode):
            return "a mapping"
        if isinstance(node, yaml.SequenceNode):
            return "a list"
        value = self.scalar(node)
        if value is None:
            return "nothing (null)"
        text = node.value if len(node.value) <= 40 else node.value[:37] + "..."
        return f"{type(value).__name__} {text!r}"

    def number(self, node: yaml.Node, what: str, positive: bool = False) -> float:
        value = self.scalar(node)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(
                node, f"{what} must be a number, not {self.kind(node)}", "write a plain number such as 0.12 or -1.57"
            )
        if not math.isfinite(value):
            raise self.fail(node, f"{what} must be finite, not {node.value}", "NaN and infinity are not allowed")
        if positive and value <= 0:
            raise self.fail(
                node,
                f"{what} must be greater than 0, not {value}",
                "scale factors are positive (mirrored meshes are not supported)"
                if what.endswith("scale") or "scale[" in what
                else "dimensions are positive lengths (full side lengths, radii, heights)",
            )
        return float(value)

    def numbers(self, node: yaml.Node, what: str, count: int, positive: bool = False) -> list[float]:
        if not isinstance(node, yaml.SequenceNode) or len(node.value) != count:
            got = f"{len(node.value)} values" if isinstance(node, yaml.SequenceNode) else self.kind(node)
            raise self.fail(
                node,
                f"{what} must be a list of {count} numbers, not {got}",
                f"write e.g. [{', '.join(['0.1'] * count)}]",
            )
        return [self.number(item, f"{what}[{i}]", positive) for i, item in enumerate(node.value)]

    def string(self, node: yaml.Node, what: str) -> str:
        value = self.scalar(node)
        if not isinstance(value, str) or not value:
            raise self.fail(
                node,
                f"{what} must be a non-empty text, not {self.kind(node)}",
                'quote it if it looks like a number: "12"',
            )
        return value

    def boolean(self, node: yaml.Node, what: str) -> bool:
        value = self.scalar(node)
        if not isinstance(value, bool):
            raise self.fail(node, f"{what} must be true or false, not {self.kind(node)}", "write true or false")
        return value

    def sequence(self, node: yaml.Node, what: str) -> list[yaml.Node]:
        if not isinstance(node, yaml.SequenceNode):
            raise self.fail(
                node, f"{what} must be a list, not {self.kind(node)}", "write it as a list of '- ...' entries"
            )
        return list(node.value)

    # --- the format

    def scene(self, root: yaml.Node) -> Scene:
        top = self.mapping(root, "the scene", ("version", "units", "description", "robot", "obstacles"))
        if "version" in top:
            version = self.scalar(top["version"].value)
            if version != 1 or isinstance(version, bool):
                raise self.fail(
                    top["version"].value,
                    f"unknown scene format version {top['version'].value.value!r}",
                    "this Sarathi reads version 1",
                )
        if "units" in top:
            units = self.scalar(top["units"].value)
            if units not in UNITS_M:
                raise self.fail(top["units"].value, f"unknown units {top['units'].value.value!r}", "units is m or mm")
            self.unit = UNITS_M[units]
        if "description" in top and not isinstance(self.scalar(top["description"].value), str):
            raise self.fail(top["description"].value, "description must be text", "quote it")
        robot_pose, robot_file = np.eye(4), ""
        if "robot" in top:
            robot = self.mapping(top["robot"].value, "robot", ("pose", "file"))
            if "pose" in robot:
                robot_pose = self.pose(robot["pose"].value, "robot.pose")
            if "file" in robot:
                robot_file = self.string(robot["file"].value, "robot.file")
        obstacles: list[Obstacle] = []
        first_place: dict[str, str] = {}
        if "obstacles" in top and self.scalar(top["obstacles"].value) is not None:
            for index, item in enumerate(self.sequence(top["obstacles"].value, "obstacles")):
                obstacle, id_node = self.obstacle(item, index)
                if obstacle.id in first_place:
                    raise self.fail(
                        id_node,
                        f"duplicate obstacle id '{obstacle.id}' (first at {first_place[obstacle.id]})",
                        "give every obstacle its own id",
                    )
                first_place[obstacle.id] = self.where(id_node)
                obstacles.append(obstacle)
        return Scene(obstacles=tuple(obstacles), robot_pose=robot_pose, robot_file=robot_file)

    def pose(self, node: yaml.Node, what: str) -> np.ndarray:
        entries = self.mapping(node, what, ("xyz", "rpy"))
        xyz = self.numbers(entries["xyz"].value, f"{what}.xyz", 3) if "xyz" in entries else [0.0] * 3
        rpy = self.numbers(entries["rpy"].value, f"{what}.rpy", 3) if "rpy" in entries else [0.0] * 3
        return pose_matrix([v * self.unit for v in xyz], rpy)

    def obstacle(self, node: yaml.Node, index: int) -> tuple[Obstacle, yaml.Node]:
        what = f"obstacles[{index}]"
        entries = self.mapping(node, what, ("id", "pose", "check_collision", "parts", *SHAPE_KEYS), ("id",))
        obstacle_id = self.string(entries["id"].value, f"{what}.id")
        what = f"obstacle '{obstacle_id}'"
        pose = self.pose(entries["pose"].value, f"{what}.pose") if "pose" in entries else np.eye(4)
        check = (
            self.boolean(entries["check_collision"].value, f"{what}.check_collision")
            if "check_collision" in entries
            else True
        )
        shape_keys = [key for key in SHAPE_KEYS if key in entries]
        if "parts" in entries:
            if shape_keys:
                raise self.fail(
                    entries[shape_keys[0]].key,
                    f"{what} has both 'parts' and '{shape_keys[0]}'",
                    "put every shape into 'parts', or use one shape key without 'parts'",
                )
            items = self.sequence(entries["parts"].value, f"{what}.parts")
            if not items:
                raise self.fail(entries["parts"].value, f"{what}.parts is empty", "give at least one part")
            parts = tuple(self.part(item, f"{what}.parts[{i}]", pose) for i, item in enumerate(items))
        else:
            shape = self.shape(entries, node, what)
            parts = (Part(shape, pose),)
        source = format_location(self.source, node.start_mark.line + 1)
        return Obstacle(obstacle_id, parts, check, source), entries["id"].value

    def part(self, node: yaml.Node, what: str, obstacle_pose: np.ndarray) -> Part:
        entries = self.mapping(node, what, ("pose", *SHAPE_KEYS))
        pose = self.pose(entries["pose"].value, f"{what}.pose") if "pose" in entries else np.eye(4)
        return Part(self.shape(entries, node, what), obstacle_pose @ pose)

    def shape(self, entries: dict[str, _Entry], node: yaml.Node, what: str) -> Shape:
        keys = [key for key in SHAPE_KEYS if key in entries]
        if len(keys) != 1:
            place = entries[keys[1]].key if len(keys) > 1 else node
            raise self.fail(
                place,
                f"{what} needs exactly one shape, found {len(keys)} ({', '.join(keys) or 'none'})",
                f"give one of {', '.join(SHAPE_KEYS)} (several shapes: a 'parts' list)",
            )
        key, value = keys[0], entries[keys[0]].value
        u = self.unit
        if key == "box":
            return Shape.box(*(v * u for v in self.numbers(value, f"{what}.box", 3, positive=True)))
        if key == "cylinder":
            fields = self.mapping(value, f"{what}.cylinder", ("radius", "height"), ("radius", "height"))
            return Shape.cylinder(
                self.number(fields["radius"].value, f"{what}.cylinder.radius", True) * u,
                self.number(fields["height"].value, f"{what}.cylinder.height", True) * u,
            )
        if key == "sphere":
            fields = self.mapping(value, f"{what}.sphere", ("radius",), ("radius",))
            return Shape.sphere(self.number(fields["radius"].value, f"{what}.sphere.radius", True) * u)
        return self.mesh(value, f"{what}.mesh")

    def mesh(self, node: yaml.Node, what: str) -> Shape:
        fields = self.mapping(node, what, ("file", "scale", "vertices", "triangles"))
        scale = np.ones(3)
        if "scale" in fields:
            value = fields["scale"].value
            scale = (
                np.array(self.numbers(value, f"{what}.scale", 3, positive=True))
                if isinstance(value, yaml.SequenceNode)
                else np.full(3, self.number(value, f"{what}.scale", positive=True))
            )
        if ("file" in fields) == ("vertices" in fields):
            raise self.fail(
                node,
                f"{what} needs either 'file' or 'vertices' (with 'triangles')",
                "write mesh: {file: part.stl} or mesh: {vertices: [...], triangles: [...]}",
            )
        if "file" in fields:
            if "triangles" in fields:
                raise self.fail(
                    fields["triangles"].key,
                    f"{what} has 'triangles' next to 'file'",
                    "triangles come from the file; remove them",
                )
            vertices, triangles = self.mesh_file(fields["file"].value, what)
        else:
            if "triangles" not in fields:
                raise self.fail(node, f"{what} has vertices but no 'triangles'", "add triangles: [[0, 1, 2], ...]")
            vertices = np.array(
                [
                    self.numbers(v, f"{what}.vertices[{i}]", 3)
                    for i, v in enumerate(self.sequence(fields["vertices"].value, f"{what}.vertices"))
                ],
                dtype=float,
            ).reshape(-1, 3)
            triangles = self.triangles(fields["triangles"].value, what, len(vertices))
        if len(triangles) == 0:
            raise self.fail(node, f"{what} has no triangles", "a mesh needs at least one triangle")
        return Shape.mesh(vertices * scale * self.unit, triangles)

    def triangles(self, node: yaml.Node, what: str, vertex_count: int) -> np.ndarray:
        rows: list[list[int]] = []
        for i, item in enumerate(self.sequence(node, f"{what}.triangles")):
            values = self.numbers(item, f"{what}.triangles[{i}]", 3)
            for value, value_node in zip(values, item.value):
                if value != int(value) or not 0 <= value < vertex_count:
                    raise self.fail(
                        value_node,
                        f"{what}.triangles[{i}] has {value:g}, not a vertex index",
                        f"indices are whole numbers from 0 to {vertex_count - 1}",
                    )
            rows.append([int(v) for v in values])
        return np.array(rows, dtype=np.int64).reshape(-1, 3)

    def mesh_file(self, node: yaml.Node, what: str) -> tuple[np.ndarray, np.ndarray]:
        name = self.string(node, f"{what}.file")
        path = pathlib.Path(name).expanduser()
        if not path.is_absolute():
            path = self.base_dir / path
        if not path.is_file():
            raise self.fail(
                node,
                f"mesh file '{name}' not found (looked for {path})",
                f"mesh files are relative to the scene file's directory ({self.base_dir})",
            )
        import trimesh  # only scenes with mesh files pay for importing it

        try:
            mesh = trimesh.load(str(path), force="mesh")
        except Exception as exc:  # trimesh raises many kinds for unreadable files
            raise self.fail(
                node,
                f"cannot read mesh file '{name}': {type(exc).__name__}: {exc}",
                "use an STL, OBJ or PLY file that trimesh can read",
            ) from None
        vertices = np.asarray(getattr(mesh, "vertices", np.empty((0, 3))), dtype=float).reshape(-1, 3)
        faces = np.asarray(getattr(mesh, "faces", np.empty((0, 3))), dtype=np.int64).reshape(-1, 3)
        if len(faces) == 0:
            raise self.fail(node, f"mesh file '{name}' has no triangles", "export the mesh with its faces")
        return vertices, faces


class YamlSceneLoader(SceneLoader):
    """Sarathi's YAML scene format (module `sarathi_planner.scene.yaml_format`), in metres."""

    interface_version = 1
    summary: ClassVar[str] = "Sarathi YAML scenes (.yaml, .yml; boxes, cylinders, spheres, meshes)"
    extensions: ClassVar[tuple[str, ...]] = (".yaml", ".yml")

    _FIRST_LINE = re.compile(r"(---|%YAML|(version|units|description|robot|obstacles)\s*:)")

    @classmethod
    def sniff(cls, text: str) -> bool:
        for line in text.lstrip("\ufeff").splitlines():
            stripped = line.strip()
            if stripped and not stripped.startswith("#"):
                return cls._FIRST_LINE.match(stripped) is not None
        return False

    def load(self, text: str, source: str, base_dir: pathlib.Path) -> Scene:
        text = text.lstrip("\ufeff")
        if not text.strip():
            raise SceneError(
                "empty file: there is no scene in it",
                source=source,
                line=1,
                column=1,
                hint="a YAML scene has at least 'obstacles: []'",
            )
        loader = yaml.SafeLoader(text)
        try:
            try:
                root = loader.get_single_node()
            except yaml.MarkedYAMLError as exc:
                mark = exc.problem_mark or exc.context_mark
                raise SceneError(
                    f"YAML syntax error: {exc.problem or exc.context}",
                    "check the indentation, colons and brackets around this place",
                    source=source,
                    line=mark.line + 1 if mark else 0,
                    column=mark.column + 1 if mark else 0,
                ) from None
            except yaml.YAMLError as exc:
                raise SceneError(f"YAML error: {exc}", "the file must be YAML text", source=source) from None
            if root is None:
                raise SceneError(
                    "empty file: only comments, no scene",
                    source=source,
                    line=1,
                    column=1,
                    hint="a YAML scene has at least 'obstacles: []'",
                )
            return _Reader(loader, source, pathlib.Path(base_dir)).scene(root)
        finally:
            loader.dispose()


# ------------------------------------------------------------------------------ writing


def _shape_entry(shape: Shape) -> dict[str, Any]:
    if shape.kind is ShapeKind.BOX:
        return {"box": [float(v) for v in shape.dimensions]}
    if shape.kind is ShapeKind.CYLINDER:
        return {"cylinder": {"radius": float(shape.dimensions[0]), "height": float(shape.dimensions[1])}}
    if shape.kind is ShapeKind.SPHERE:
        return {"sphere": {"radius": float(shape.dimensions[0])}}
    assert shape.vertices is not None and shape.triangles is not None
    return {
        "mesh": {
            "vertices": np.asarray(shape.vertices, dtype=float).tolist(),
            "triangles": np.asarray(shape.triangles, dtype=int).tolist(),
        }
    }


def _pose_entry(pose: np.ndarray) -> dict[str, list[float]]:
    xyz, rpy = xyz_rpy(pose)
    return {"xyz": xyz, "rpy": rpy}


def dump_yaml(scene: Scene) -> str:
    """The YAML text of `scene` (metres; meshes inline), which `YamlSceneLoader` reads back.

    Raises:
        SceneError: a pose that is not rigid (cannot be written as xyz/rpy).
    """
    document: dict[str, Any] = {"version": 1}
    robot: dict[str, Any] = {"pose": _pose_entry(scene.robot_pose)}
    if scene.robot_file:
        robot["file"] = scene.robot_file
    document["robot"] = robot
    obstacles = []
    for obstacle in scene.obstacles:
        if not obstacle.parts:
            raise SceneError(
                f"obstacle '{obstacle.id}' has no parts, which the YAML format cannot hold",
                hint="remove the empty obstacle, or give it a shape",
            )
        entry: dict[str, Any] = {"id": obstacle.id}
        if len(obstacle.parts) == 1:
            entry["pose"] = _pose_entry(obstacle.parts[0].pose)
            entry.update(_shape_entry(obstacle.parts[0].shape))
        else:
            entry["parts"] = [{"pose": _pose_entry(part.pose), **_shape_entry(part.shape)} for part in obstacle.parts]
        entry["check_collision"] = bool(obstacle.check_collision)
        obstacles.append(entry)
    document["obstacles"] = obstacles
    body = yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=100)
    return "# Sarathi scene: lengths in m, angles in rad\n" + body
