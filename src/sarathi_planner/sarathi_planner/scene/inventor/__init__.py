"""Open Inventor 2.x ASCII / MPK scene files (thesis appendix B) read into a `Scene`.

Written from the format's definition, for the subset that describes planning
scenes. A file must start with the header ``#Inventor V2.x ascii``; ``#`` starts a
comment to the end of the line.

Nodes read:

- Grouping: ``Separator`` (saves the traversal state and restores it after its
  children), ``TransformSeparator`` (saves only the transform), ``Group`` (no
  saving), ``Switch`` (``whichChild``: -1 none (default), -3 all, k the k-th child).
- Transforms, each post-multiplying the current matrix (so, within a separator,
  they accumulate left to right and a shape uses the product of every transform
  before it): ``Translation {translation x y z}``, ``Rotation {rotation ax ay az
  angle}`` (axis, radians; a zero axis is no rotation), ``RotationXYZ {axis X angle
  a}``, ``Scale {scaleFactor x y z}``, ``Transform {translation rotation scaleFactor
  scaleOrientation center}`` (T·C·R·SR·S·SR⁻¹·C⁻¹, as SoTransform),
  ``MatrixTransform {matrix m00 .. m33}`` (Inventor's row-vector convention).
- Shapes, centred on their frame: ``Cube {width height depth}`` (along x, y, z;
  default 2 2 2), ``Cylinder {parts radius height}`` (axis along Inventor's local
  y; default 1 and 2; turned into Sarathi's z-axis cylinder by a -90° turn about
  x; ``parts`` other than ALL is ignored: collision uses the solid), ``Sphere
  {radius}`` (default 1), ``Coordinate3 {point [...]}`` with ``IndexedFaceSet
  {coordIndex [...]}`` (polygons fan-triangulated into a mesh).
- ``File {name "x.iv"}``: the children of another Inventor file, named relative
  to the including file's directory; like a group (its transforms carry on after
  it, as SoFile's do). A file that includes itself, directly or not, is refused.
- MPK's nodes (separators with fields of their own): ``mpkRobot {fileName
  translation rotation}`` gives `Scene.robot_pose` (current matrix · T · R) and
  `Scene.robot_file`; ``mpkObstacle {...}`` gives the obstacle named by its DEF
  name; ``mpkIncludeFile {fileName}`` reads another scene file (obstacles, robot,
  or shapes of the enclosing obstacle) inside a separator.
- ``DEF name`` / ``USE name``: a USE repeats the DEF'd node with the current state.
  ``DEF __triangulate__`` marks a node whose shapes (and, for a group or File,
  every shape under it) are checked for collision. An obstacle's other shapes are
  kept with ``check_collision`` False; an obstacle with both becomes two
  obstacles, ``name`` (checked) and ``name.visual``.

Any other node type is skipped (its braces balanced), with one warning per load
listing those met inside obstacles; a skipped node that would be a collision
shape (Cone, FaceSet, ...) under ``__triangulate__`` is an error instead, so that
nothing is silently left out of collision checking. Shapes outside every
mpkObstacle are not part of the planning scene (logged).

Units: Inventor/MPK files are in millimetres (`InventorOptions.length_unit_m`);
translations, centres and dimensions become metres, scale factors and angles stay.
A transform that makes a Sphere an ellipsoid, or a Cylinder elliptic or sheared,
is refused (Sarathi's primitives cannot represent them); a sheared Cube becomes an
exact 8-vertex mesh.

Errors are `SceneError` (INVALID_SCENE) with file, line, column and a hint.

The package reads a file in three stages, one module each: `lexer` (text to
tokens, the header check), `parser` (tokens to a syntax tree of `Node`), `evaluator`
(the tree to a `Scene`); `loader` is the `SceneLoader` plugin that runs them, and
`geometry` holds the matrices they share. The names below are re-exported here.
"""

from sarathi_planner.scene.inventor.evaluator import (
    ROBOT_FILE_ORIGINS,
    TRIANGULATE,
    UNSUPPORTED_SHAPES,
    InventorOptions,
    evaluate,
)
from sarathi_planner.scene.inventor.geometry import CYLINDER_Z_TO_Y, axis_angle_matrix, scale_matrix, translation_matrix
from sarathi_planner.scene.inventor.lexer import HEADER_HINT, NUMBER_HINT, Token, TokenKind, check_header, tokenize
from sarathi_planner.scene.inventor.loader import InventorLoader
from sarathi_planner.scene.inventor.parser import (
    BITMASK,
    BOOL,
    ENUM,
    FLOAT,
    INT,
    MATRIX,
    MF_INT,
    MF_VEC3,
    NODE_TYPES,
    ROTATION,
    STRING,
    VEC3,
    Field,
    Location,
    Node,
    NodeSpec,
    parse,
)

__all__ = [
    "BITMASK",
    "BOOL",
    "CYLINDER_Z_TO_Y",
    "ENUM",
    "FLOAT",
    "HEADER_HINT",
    "INT",
    "MATRIX",
    "MF_INT",
    "MF_VEC3",
    "NODE_TYPES",
    "NUMBER_HINT",
    "ROBOT_FILE_ORIGINS",
    "ROTATION",
    "STRING",
    "TRIANGULATE",
    "UNSUPPORTED_SHAPES",
    "VEC3",
    "Field",
    "InventorLoader",
    "InventorOptions",
    "Location",
    "Node",
    "NodeSpec",
    "Token",
    "TokenKind",
    "axis_angle_matrix",
    "check_header",
    "evaluate",
    "parse",
    "scale_matrix",
    "tokenize",
    "translation_matrix",
]
