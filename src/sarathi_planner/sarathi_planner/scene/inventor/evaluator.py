"""Inventor evaluator: takes a syntax tree (`parser.Node` list) and options, gives a `Scene` (`evaluate`).

Walks the tree as Inventor traverses it (separators save the state, transforms
post-multiply the current matrix), turns millimetres into metres, makes a `Part` of
each shape under an mpkObstacle, reads the robot's pose and file from mpkRobot, and
follows File / mpkIncludeFile into other files (parsed with `parser.parse`).
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import pathlib
from collections.abc import Callable

import numpy as np

from sarathi_planner.scene.errors import SceneError, format_location
from sarathi_planner.scene.inventor.geometry import (
    BOX_TRIANGLES,
    CYLINDER_Z_TO_Y,
    axis_angle_matrix,
    mesh_part,
    orthogonal_columns,
    pose_matrix,
    rotation_of,
    scale_matrix,
    translation_matrix,
)
from sarathi_planner.scene.inventor.parser import Field, Location, Node, parse
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape

#: Where the origin of a thesis-era MPK robot model lies in Sarathi's URDF base frame.
#: MPK's kuka.rob has its origin inside the base, 185 mm above its underside (thesis
#: figure B.1; the appendix's `translation -100 85 185` stands it on the table),
#: while the URDF's base_link is the underside: the scene's robot pose is corrected so.
ROBOT_FILE_ORIGINS: dict[str, np.ndarray] = {
    "kuka.rob": np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0.185], [0, 0, 0, 1.0]]),
}

logger = logging.getLogger(__name__)

TRIANGULATE = "__triangulate__"

#: Skipped node types that would be collision geometry: an error under __triangulate__.
UNSUPPORTED_SHAPES = frozenset(
    {
        "Cone",
        "FaceSet",
        "TriangleStripSet",
        "IndexedTriangleStripSet",
        "QuadMesh",
        "NurbsSurface",
        "IndexedNurbsSurface",
        "Text3",
        "VertexProperty",
    }
)


@dataclasses.dataclass(frozen=True)
class InventorOptions:
    """How Inventor files are read.

    Attributes:
        length_unit_m: metres per file length unit (MPK scenes: millimetres, 0.001).
        max_include_depth: deepest chain of File / mpkIncludeFile includes.
    """

    length_unit_m: float = 0.001
    max_include_depth: int = 16


@dataclasses.dataclass
class _State:
    """What a Separator saves: the current matrix (translation in m), coordinates (file units)."""

    matrix: np.ndarray
    coordinates: np.ndarray | None = None
    obstacle: _ObstacleBuilder | None = None

    def copy(self) -> _State:
        return _State(self.matrix.copy(), self.coordinates, self.obstacle)


@dataclasses.dataclass
class _ObstacleBuilder:
    id: str
    location: Location
    checked: list[Part] = dataclasses.field(default_factory=list)
    visual: list[Part] = dataclasses.field(default_factory=list)


class _Evaluator:
    def __init__(self, options: InventorOptions) -> None:
        self.options = options
        self.unit = options.length_unit_m
        self.obstacles: list[Obstacle] = []
        self.obstacle_places: dict[str, Location] = {}
        self.robot_pose = np.eye(4)
        self.robot_file = ""
        self.robot_location: Location | None = None
        self.include_stack: list[pathlib.Path] = []
        self.unnamed = 0
        self.skipped: collections.Counter[str] = collections.Counter()
        self.first_skipped: dict[str, Location] = {}
        self.handlers: dict[str, Callable[[Node, _State, bool], None]] = {
            "Separator": self.separator,
            "TransformSeparator": self.transform_separator,
            "Group": self.group,
            "Switch": self.switch,
            "Translation": self.translation,
            "Rotation": self.rotation,
            "RotationXYZ": self.rotation_xyz,
            "Scale": self.scale,
            "Transform": self.transform,
            "MatrixTransform": self.matrix_transform,
            "Cube": self.cube,
            "Cylinder": self.cylinder,
            "Sphere": self.sphere,
            "Coordinate3": self.coordinate3,
            "IndexedFaceSet": self.indexed_face_set,
            "File": self.file,
            "mpkRobot": self.mpk_robot,
            "mpkObstacle": self.mpk_obstacle,
            "mpkIncludeFile": self.mpk_include_file,
        }

    # --- traversal

    def run(self, nodes: list[Node], state: _State, checked: bool) -> None:
        for node in nodes:
            self.node(node, state, checked)

    def node(self, node: Node, state: _State, checked: bool) -> None:
        checked = checked or node.def_name == TRIANGULATE
        if not node.known:
            self.unknown(node, state, checked)
            return
        self.handlers[node.type_name](node, state, checked)

    def unknown(self, node: Node, state: _State, checked: bool) -> None:
        if checked and node.type_name in UNSUPPORTED_SHAPES:
            raise node.location.error(
                f"{node.type_name} is marked {TRIANGULATE} but Sarathi cannot check it for collision",
                "collision shapes in Inventor scenes are Cube, Cylinder, Sphere and IndexedFaceSet; "
                "replace it by one of those (or a bounding Cube / Cylinder)",
            )
        if state.obstacle is not None:
            self.skipped[node.type_name] += 1
            self.first_skipped.setdefault(node.type_name, node.location)
        else:
            logger.debug("%s: skipped %s (not a planning-scene node)", node.location, node.type_name)

    def separator(self, node: Node, state: _State, checked: bool) -> None:
        self.run(node.children, state.copy(), checked)

    def transform_separator(self, node: Node, state: _State, checked: bool) -> None:
        saved = state.matrix.copy()
        self.run(node.children, state, checked)
        state.matrix = saved

    def group(self, node: Node, state: _State, checked: bool) -> None:
        self.run(node.children, state, checked)

    def switch(self, node: Node, state: _State, checked: bool) -> None:
        which = int(node.value("whichChild", (-1.0,))[0])
        if which == -3:
            self.run(node.children, state, checked)
        elif 0 <= which < len(node.children):
            self.node(node.children[which], state, checked)
        elif which >= len(node.children):
            raise node.fields["whichChild"].location.error(
                f"Switch.whichChild {which} names no child (it has {len(node.children)})",
                "children count from 0; -1 selects none, -3 all",
            )

    # --- transforms

    def length(self, values) -> np.ndarray:
        return np.asarray(values, dtype=float) * self.unit

    def translation(self, node: Node, state: _State, checked: bool) -> None:
        state.matrix = state.matrix @ translation_matrix(self.length(node.value("translation", (0, 0, 0))))

    def rotation(self, node: Node, state: _State, checked: bool) -> None:
        ax, ay, az, angle = node.value("rotation", (0, 0, 1, 0))
        state.matrix = state.matrix @ axis_angle_matrix((ax, ay, az), angle)

    def rotation_xyz(self, node: Node, state: _State, checked: bool) -> None:
        axis = node.value("axis", ("X",))[0]
        axes = {"X": (1, 0, 0), "Y": (0, 1, 0), "Z": (0, 0, 1)}
        if axis not in axes:
            raise node.fields["axis"].location.error(
                f"RotationXYZ.axis '{axis}' is not X, Y or Z", "write 'axis X', 'axis Y' or 'axis Z'"
            )
        state.matrix = state.matrix @ axis_angle_matrix(axes[axis], node.value("angle", (0.0,))[0])

    def scale(self, node: Node, state: _State, checked: bool) -> None:
        state.matrix = state.matrix @ scale_matrix(node.value("scaleFactor", (1, 1, 1)))

    def transform(self, node: Node, state: _State, checked: bool) -> None:
        centre = self.length(node.value("center", (0, 0, 0)))
        *axis, angle = node.value("rotation", (0, 0, 1, 0))
        *scale_axis, scale_angle = node.value("scaleOrientation", (0, 0, 1, 0))
        orientation = axis_angle_matrix(scale_axis, scale_angle)
        state.matrix = (
            state.matrix
            @ translation_matrix(self.length(node.value("translation", (0, 0, 0))))
            @ translation_matrix(centre)
            @ axis_angle_matrix(axis, angle)
            @ orientation
            @ scale_matrix(node.value("scaleFactor", (1, 1, 1)))
            @ orientation.T
            @ translation_matrix(-centre)
        )

    def matrix_transform(self, node: Node, state: _State, checked: bool) -> None:
        rows = np.asarray(node.value("matrix", tuple(np.eye(4).ravel())), dtype=float).reshape(4, 4)
        if np.any(rows[:3, 3] != 0.0) or rows[3, 3] != 1.0:
            raise node.location.error(
                "MatrixTransform with a projective part cannot place a shape",
                "its fourth column must be 0 0 0 1 (Inventor writes the translation in the fourth row)",
            )
        matrix = rows.T.copy()
        matrix[:3, 3] *= self.unit
        state.matrix = state.matrix @ matrix

    # --- shapes

    def dimension(self, node: Node, name: str, default: float) -> float:
        value = node.value(name, (default,))[0]
        if value <= 0:
            where = node.fields[name].location if name in node.fields else node.location
            raise where.error(
                f"{node.type_name}.{name} must be greater than 0, not {value:g}",
                "dimensions are full lengths (radii for radius) in millimetres",
            )
        return float(value) * self.unit

    def check_not_flat(self, node: Node, linear: np.ndarray) -> None:
        norms = np.linalg.norm(linear, axis=0)
        if np.min(norms) == 0.0 or abs(np.linalg.det(linear)) <= 1e-12 * float(np.prod(norms)):
            raise node.location.error(
                f"the transforms before this {node.type_name} flatten it (a scale factor of 0?)",
                "every scaleFactor must be non-zero",
            )

    def add(self, part: Part, node: Node, state: _State, checked: bool) -> None:
        if state.obstacle is None:
            logger.info(
                "%s: %s outside every mpkObstacle is not part of the planning scene", node.location, node.type_name
            )
            return
        (state.obstacle.checked if checked else state.obstacle.visual).append(part)

    def cube(self, node: Node, state: _State, checked: bool) -> None:
        size = np.array(
            [
                self.dimension(node, "width", 2.0),
                self.dimension(node, "height", 2.0),
                self.dimension(node, "depth", 2.0),
            ]
        )
        linear = state.matrix[:3, :3]
        self.check_not_flat(node, linear)
        if orthogonal_columns(linear, ((0, 1), (0, 2), (1, 2))):
            norms = np.linalg.norm(linear, axis=0)
            part = Part(Shape.box(*(size * norms)), pose_matrix(rotation_of(linear, 0), state.matrix[:3, 3]))
        else:  # sheared by a non-uniform scale: an exact parallelepiped
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size / 2
            part = mesh_part(corners, BOX_TRIANGLES, state.matrix)
        self.add(part, node, state, checked)

    def sphere(self, node: Node, state: _State, checked: bool) -> None:
        radius = self.dimension(node, "radius", 1.0)
        linear = state.matrix[:3, :3]
        self.check_not_flat(node, linear)
        norms = np.linalg.norm(linear, axis=0)
        if not (orthogonal_columns(linear, ((0, 1), (0, 2), (1, 2))) and np.ptp(norms) <= 1e-9 * float(np.max(norms))):
            raise node.location.error(
                "a non-uniform Scale makes this Sphere an ellipsoid, which Sarathi cannot represent",
                "scale spheres by the same factor along x, y and z (or make it a mesh in a YAML scene)",
            )
        part = Part(Shape.sphere(radius * norms[0]), pose_matrix(rotation_of(linear, 0), state.matrix[:3, 3]))
        self.add(part, node, state, checked)

    def cylinder(self, node: Node, state: _State, checked: bool) -> None:
        radius = self.dimension(node, "radius", 1.0)
        height = self.dimension(node, "height", 2.0)
        parts = set(node.value("parts", ("ALL",)))
        unknown = parts - {"SIDES", "TOP", "BOTTOM", "ALL"}
        if unknown:
            raise node.fields["parts"].location.error(
                f"Cylinder.parts '{' | '.join(sorted(unknown))}' is not SIDES, TOP, BOTTOM or ALL",
                "write e.g. 'parts ALL' or 'parts (SIDES | TOP)'",
            )
        if "ALL" not in parts and parts != {"SIDES", "TOP", "BOTTOM"}:
            logger.warning(
                "%s: Cylinder.parts %s ignored: collision checking uses the solid cylinder",
                node.location,
                " | ".join(sorted(parts)),
            )
        linear = state.matrix[:3, :3]
        self.check_not_flat(node, linear)
        norms = np.linalg.norm(linear, axis=0)
        if not (
            orthogonal_columns(linear, ((0, 1), (0, 2), (1, 2)))
            and abs(norms[0] - norms[2]) <= 1e-9 * max(norms[0], norms[2])
        ):
            raise node.location.error(
                "a non-uniform Scale makes this Cylinder elliptic or sheared, which Sarathi cannot represent",
                "scale a cylinder by the same factor across its axis (Inventor's x and z); "
                "scaling along its axis (y) alone is fine",
            )
        # Inventor's y-axis cylinder in the (rotation-only) frame; our z axis onto that y axis
        rotation = rotation_of(linear, 0) @ CYLINDER_Z_TO_Y
        part = Part(Shape.cylinder(radius * norms[0], height * norms[1]), pose_matrix(rotation, state.matrix[:3, 3]))
        self.add(part, node, state, checked)

    def coordinate3(self, node: Node, state: _State, checked: bool) -> None:
        state.coordinates = np.asarray(node.value("point", (0.0, 0.0, 0.0)), dtype=float).reshape(-1, 3)

    def indexed_face_set(self, node: Node, state: _State, checked: bool) -> None:
        if state.coordinates is None:
            raise node.location.error(
                "IndexedFaceSet without coordinates",
                "put a Coordinate3 { point [...] } before it, in the same separator",
            )
        points = state.coordinates
        triangles: list[tuple[int, int, int]] = []
        polygon: list[int] = []
        for value in (*node.value("coordIndex", ()), -1.0):
            index = int(value)
            if index < 0:
                triangles.extend((polygon[0], polygon[k], polygon[k + 1]) for k in range(1, len(polygon) - 1))
                polygon = []
            elif index >= len(points):
                raise node.fields["coordIndex"].location.error(
                    f"IndexedFaceSet.coordIndex {index} is past the {len(points)} points of Coordinate3",
                    "indices count from 0; -1 ends a face",
                )
            else:
                polygon.append(index)
        if not triangles:
            logger.warning("%s: IndexedFaceSet without faces skipped", node.location)
            return
        part = mesh_part(points * self.unit, np.array(triangles, dtype=np.int64), state.matrix)
        self.add(part, node, state, checked)

    # --- files and MPK nodes

    def include(self, field: Field, state: _State, checked: bool) -> None:
        name = str(field.values[0])
        path = pathlib.Path(name).expanduser()
        if not path.is_absolute():
            path = field.location.base_dir / path
        if not path.is_file():
            raise field.location.error(
                f"missing include file '{name}' (looked for {path})",
                f"names are relative to the directory of the including file ({field.location.base_dir})",
            )
        resolved = path.resolve()
        if resolved in self.include_stack:
            chain = " -> ".join(p.name for p in [*self.include_stack, resolved])
            raise field.location.error(
                f"recursive include: {chain}", "a file must not include itself, directly or through others"
            )
        if len(self.include_stack) >= self.options.max_include_depth:
            raise field.location.error(
                f"includes nested deeper than {self.options.max_include_depth}", "flatten the chain of included files"
            )
        try:
            text = path.read_text(encoding="utf-8-sig")
        except (OSError, UnicodeDecodeError) as exc:
            raise field.location.error(
                f"cannot read include file '{name}': {exc}", "included files are UTF-8 text"
            ) from None
        self.include_stack.append(resolved)
        try:
            nodes = parse(text, str(path), resolved.parent)
            self.run(nodes, state, checked)
        except SceneError as exc:
            if exc.source == field.location.source:
                raise
            raise SceneError(
                f"{exc.reason} (in the file included at {field.location})",
                exc.hint,
                source=exc.source,
                line=exc.line,
                column=exc.column,
            ) from None
        finally:
            self.include_stack.pop()

    def required(self, node: Node, name: str) -> Field:
        if name not in node.fields:
            raise node.location.error(
                f"{node.type_name} without {name}", f'write {node.type_name} {{ {name} "file.iv" }}'
            )
        return node.fields[name]

    def file(self, node: Node, state: _State, checked: bool) -> None:
        self.include(self.required(node, "name"), state, checked)

    def mpk_include_file(self, node: Node, state: _State, checked: bool) -> None:
        inner = state.copy()
        self.include(self.required(node, "fileName"), inner, checked)
        self.run(node.children, inner, checked)

    def mpk_robot(self, node: Node, state: _State, checked: bool) -> None:
        if state.obstacle is not None:
            raise node.location.error(
                f"mpkRobot inside the mpkObstacle '{state.obstacle.id}'", "place mpkRobot outside every mpkObstacle"
            )
        if self.robot_location is not None:
            raise node.location.error(
                f"a second mpkRobot (the first is at {self.robot_location})",
                "a Sarathi scene places one robot; remove one of them",
            )
        *axis, angle = node.value("rotation", (0, 0, 1, 0))
        self.robot_pose = (
            state.matrix
            @ translation_matrix(self.length(node.value("translation", (0, 0, 0))))
            @ axis_angle_matrix(axis, angle)
        )
        self.robot_file = str(node.value("fileName", ("",))[0])
        origin = ROBOT_FILE_ORIGINS.get(pathlib.PurePath(self.robot_file).name)
        if origin is not None:  # the MPK model's origin, expressed in our URDF's base frame
            self.robot_pose = self.robot_pose @ np.linalg.inv(origin)
        self.robot_location = node.location
        if node.children:
            logger.warning("%s: the child nodes of mpkRobot are ignored", node.location)

    def mpk_obstacle(self, node: Node, state: _State, checked: bool) -> None:
        if state.obstacle is not None:
            raise node.location.error(
                f"mpkObstacle inside the mpkObstacle '{state.obstacle.id}'",
                "close the first obstacle before opening the next",
            )
        if node.def_name and node.def_name != TRIANGULATE:
            obstacle_id = node.def_name
        else:
            self.unnamed += 1
            obstacle_id = f"obstacle_{self.unnamed}"
            logger.warning("%s: mpkObstacle without a DEF name is called '%s'", node.location, obstacle_id)
        builder = _ObstacleBuilder(obstacle_id, node.location)
        inner = state.copy()
        inner.obstacle = builder
        self.run(node.children, inner, checked)
        source = format_location(node.location.source, node.location.line)
        made: list[Obstacle] = []
        if builder.checked:
            made.append(Obstacle(obstacle_id, tuple(builder.checked), True, source))
        if builder.visual:
            made.append(
                Obstacle(
                    obstacle_id + ".visual" if builder.checked else obstacle_id, tuple(builder.visual), False, source
                )
            )
        if not made:
            logger.warning("%s: mpkObstacle '%s' has no shapes and is left out", node.location, obstacle_id)
        for obstacle in made:
            if obstacle.id in self.obstacle_places:
                raise node.location.error(
                    f"duplicate obstacle id '{obstacle.id}' (also at {self.obstacle_places[obstacle.id]})",
                    "give every mpkObstacle its own DEF name",
                )
            self.obstacle_places[obstacle.id] = node.location
            self.obstacles.append(obstacle)

    def report_skipped(self) -> None:
        if self.skipped:
            listed = ", ".join(
                f"{name} ({count}, first at {self.first_skipped[name]})" for name, count in sorted(self.skipped.items())
            )
            logger.warning("skipped node types Sarathi does not read, inside obstacles: %s", listed)


def evaluate(nodes: list[Node], options: InventorOptions, own_path: pathlib.Path | None = None) -> Scene:
    """The scene that the top-level `nodes` describe.

    Args:
        nodes: a parsed file (`parser.parse`).
        options: units and include depth.
        own_path: the resolved file the nodes came from, if any: including it again is refused.

    Raises:
        SceneError: with the place of the problem and a hint.
    """
    evaluator = _Evaluator(options)
    if own_path is not None:
        evaluator.include_stack.append(own_path)
    evaluator.run(nodes, _State(np.eye(4)), False)
    evaluator.report_skipped()
    return Scene(obstacles=tuple(evaluator.obstacles), robot_pose=evaluator.robot_pose, robot_file=evaluator.robot_file)
