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
"""

from __future__ import annotations

import collections
import dataclasses
import enum
import logging
import math
import pathlib
import re
from typing import Callable, ClassVar

import numpy as np

from sarathi_planner.scene.errors import SceneError, format_location
from sarathi_planner.scene.loaders import SceneLoader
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
NUMBER_HINT = "numbers look like 120, -1.57, 0.5 or 1e-3"

# ------------------------------------------------------------------------------ tokens


class TokenKind(enum.Enum):
    WORD = "word"
    NUMBER = "number"
    STRING = "string"
    LBRACE = "{"
    RBRACE = "}"
    LBRACKET = "["
    RBRACKET = "]"
    LPAREN = "("
    RPAREN = ")"
    BAR = "|"
    COMMA = ","
    EOF = "end of file"


@dataclasses.dataclass(frozen=True)
class Token:
    """One token; `value` is the float of a NUMBER, the unescaped text of a STRING."""

    kind: TokenKind
    text: str
    line: int
    column: int
    value: float | str | None = None


_PUNCTUATION = {"{": TokenKind.LBRACE, "}": TokenKind.RBRACE, "[": TokenKind.LBRACKET,
                "]": TokenKind.RBRACKET, "(": TokenKind.LPAREN, ")": TokenKind.RPAREN,
                "|": TokenKind.BAR, ",": TokenKind.COMMA}
_DELIMITERS = frozenset('{}[](),|"#')
_NUMBER_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_HEX_RE = re.compile(r"[+-]?0[xX][0-9a-fA-F]+")
_NUMBER_START_RE = re.compile(r"[+-]?\.?\d")   # what must be a number ("../x.png" is a word)


def tokenize(text: str, source: str = "<string>") -> list[Token]:
    """The tokens of `text`, ending with an EOF token; comments dropped.

    Lines and columns are 1-based (a tab counts as one column).

    Raises:
        SceneError: a bad number (``12x``, ``1.2.3``) or an unterminated string.
    """
    tokens: list[Token] = []
    i, line, column, n = 0, 1, 1, len(text)
    while i < n:
        ch = text[i]
        if ch == "\n":
            i, line, column = i + 1, line + 1, 1
        elif ch.isspace():
            i, column = i + 1, column + 1
        elif ch == "#":
            end = text.find("\n", i)
            end = n if end < 0 else end
            column += end - i
            i = end
        elif ch in _PUNCTUATION:
            tokens.append(Token(_PUNCTUATION[ch], ch, line, column))
            i, column = i + 1, column + 1
        elif ch == '"':
            start_line, start_column = line, column
            chars: list[str] = []
            j = i + 1
            column += 1
            while j < n and text[j] != '"':
                c = text[j]
                if c == "\\" and j + 1 < n:
                    c = text[j + 1]
                    j += 1
                    column += 1
                chars.append(c)
                if c == "\n":
                    line, column = line + 1, 0
                j += 1
                column += 1
            if j >= n:
                raise SceneError("unterminated string: the '\"' is never closed", source=source,
                                 line=start_line, column=start_column,
                                 hint='close the string with " on the same or a later line')
            value = "".join(chars)
            tokens.append(Token(TokenKind.STRING, text[i:j + 1], start_line, start_column, value))
            i, column = j + 1, column + 1
        else:
            j = i
            while j < n and text[j] not in _DELIMITERS and not text[j].isspace():
                j += 1
            word = text[i:j]
            if _NUMBER_START_RE.match(word):
                if _NUMBER_RE.fullmatch(word):
                    tokens.append(Token(TokenKind.NUMBER, word, line, column, float(word)))
                elif _HEX_RE.fullmatch(word):
                    tokens.append(Token(TokenKind.NUMBER, word, line, column, float(int(word, 16))))
                else:
                    raise SceneError(f"bad number '{word}'", hint=NUMBER_HINT, source=source,
                                     line=line, column=column)
            else:
                tokens.append(Token(TokenKind.WORD, word, line, column))
            column += j - i
            i = j
    tokens.append(Token(TokenKind.EOF, "", line, column))
    return tokens


_HEADER_RE = re.compile(r"#Inventor V(\d+)\.(\d+) (\w+)")
HEADER_HINT = "the first line of an Inventor scene must be '#Inventor V2.0 ascii'"


def check_header(text: str, source: str = "<string>") -> None:
    """Raise a SceneError unless `text` starts with an ``#Inventor V2.x ascii`` header."""
    if not text.strip():
        raise SceneError("empty file: an Inventor scene needs at least its header line",
                         hint=HEADER_HINT, source=source, line=1, column=1)
    first = text.split("\n", 1)[0].rstrip("\r")
    match = _HEADER_RE.match(first)
    if match is None:
        seen = first.strip()[:40]
        what = "a VRML header" if first.startswith("#VRML") else f"'{seen}'" if seen else "an empty line"
        raise SceneError(f"missing header: the file starts with {what}, not '#Inventor V2.x ascii'",
                         hint=HEADER_HINT, source=source, line=1, column=1)
    if match.group(1) != "2":
        raise SceneError(f"unsupported Inventor version V{match.group(1)}.{match.group(2)}",
                         hint="Sarathi reads Open Inventor V2.x ASCII files; re-save it as V2.0 ascii",
                         source=source, line=1, column=1)
    if match.group(3) != "ascii":
        raise SceneError(f"unsupported Inventor encoding '{match.group(3)}'",
                         hint="Sarathi reads ASCII Inventor files only; convert it, e.g. with "
                              "ivcat, to '#Inventor V2.0 ascii'",
                         source=source, line=1, column=match.start(3) + 1)


# ------------------------------------------------------------------------------ syntax tree


@dataclasses.dataclass(frozen=True)
class Location:
    source: str
    line: int
    column: int
    base_dir: pathlib.Path = pathlib.Path(".")

    def __str__(self) -> str:
        return format_location(self.source, self.line, self.column)

    def error(self, message: str, hint: str = "") -> SceneError:
        return SceneError(message, hint, source=self.source, line=self.line, column=self.column)


@dataclasses.dataclass
class Field:
    """A field as written: numbers are floats, strings and words are str."""

    name: str
    values: tuple
    location: Location


@dataclasses.dataclass(eq=False)
class Node:
    """A node: its type, fields, children; `known` False for a skipped type."""

    type_name: str
    location: Location
    def_name: str | None = None
    fields: dict[str, Field] = dataclasses.field(default_factory=dict)
    children: list["Node"] = dataclasses.field(default_factory=list)
    known: bool = True

    def value(self, name: str, default: tuple) -> tuple:
        found = self.fields.get(name)
        return found.values if found is not None else default


# Field kinds: how many numbers (or which token) a field takes.
FLOAT, INT, VEC3, ROTATION, MATRIX = "float", "int", "vec3", "rotation", "matrix"
STRING, ENUM, BOOL, BITMASK, MF_VEC3, MF_INT = "string", "enum", "bool", "bitmask", "mf_vec3", "mf_int"
_NUMBER_COUNT = {FLOAT: 1, INT: 1, VEC3: 3, ROTATION: 4, MATRIX: 16}


@dataclasses.dataclass(frozen=True)
class NodeSpec:
    group: bool
    fields: dict[str, str]


_SEPARATOR_FIELDS = {"renderCaching": ENUM, "boundingBoxCaching": ENUM, "renderCulling": ENUM,
                     "pickCulling": ENUM}
NODE_TYPES: dict[str, NodeSpec] = {
    "Separator": NodeSpec(True, _SEPARATOR_FIELDS),
    "TransformSeparator": NodeSpec(True, {}),
    "Group": NodeSpec(True, {}),
    "Switch": NodeSpec(True, {"whichChild": INT}),
    "Translation": NodeSpec(False, {"translation": VEC3}),
    "Rotation": NodeSpec(False, {"rotation": ROTATION}),
    "RotationXYZ": NodeSpec(False, {"axis": ENUM, "angle": FLOAT}),
    "Scale": NodeSpec(False, {"scaleFactor": VEC3}),
    "Transform": NodeSpec(False, {"translation": VEC3, "rotation": ROTATION, "scaleFactor": VEC3,
                                  "scaleOrientation": ROTATION, "center": VEC3}),
    "MatrixTransform": NodeSpec(False, {"matrix": MATRIX}),
    "Cube": NodeSpec(False, {"width": FLOAT, "height": FLOAT, "depth": FLOAT}),
    "Cylinder": NodeSpec(False, {"parts": BITMASK, "radius": FLOAT, "height": FLOAT}),
    "Sphere": NodeSpec(False, {"radius": FLOAT}),
    "Coordinate3": NodeSpec(False, {"point": MF_VEC3}),
    "IndexedFaceSet": NodeSpec(False, {"coordIndex": MF_INT, "materialIndex": MF_INT,
                                       "normalIndex": MF_INT, "textureCoordIndex": MF_INT}),
    "File": NodeSpec(False, {"name": STRING}),
    "mpkRobot": NodeSpec(True, {"fileName": STRING, "translation": VEC3, "rotation": ROTATION,
                                **_SEPARATOR_FIELDS}),
    "mpkObstacle": NodeSpec(True, dict(_SEPARATOR_FIELDS)),
    "mpkIncludeFile": NodeSpec(True, {"fileName": STRING, **_SEPARATOR_FIELDS}),
}

#: Skipped node types that would be collision geometry: an error under __triangulate__.
UNSUPPORTED_SHAPES = frozenset({
    "Cone", "FaceSet", "TriangleStripSet", "IndexedTriangleStripSet", "QuadMesh",
    "NurbsSurface", "IndexedNurbsSurface", "Text3", "VertexProperty"})


def _describe(token: Token) -> str:
    if token.kind is TokenKind.EOF:
        return "the end of the file"
    return f'"{token.value}"' if token.kind is TokenKind.STRING else f"'{token.text}'"


class _Parser:
    def __init__(self, tokens: list[Token], source: str, base_dir: pathlib.Path) -> None:
        self.tokens = tokens
        self.pos = 0
        self.source = source
        self.base_dir = base_dir
        self.names: dict[str, Node] = {}

    def peek(self, ahead: int = 0) -> Token:
        return self.tokens[min(self.pos + ahead, len(self.tokens) - 1)]

    def take(self) -> Token:
        token = self.tokens[self.pos]
        if token.kind is not TokenKind.EOF:
            self.pos += 1
        return token

    def at(self, token: Token) -> Location:
        return Location(self.source, token.line, token.column, self.base_dir)

    def fail(self, token: Token, message: str, hint: str = "") -> SceneError:
        return self.at(token).error(message, hint)

    def parse_file(self) -> list[Node]:
        nodes: list[Node] = []
        while self.peek().kind is not TokenKind.EOF:
            if self.peek().kind is TokenKind.RBRACE:
                raise self.fail(self.peek(), "unbalanced braces: '}' without a matching '{'",
                                "remove this '}' or add the '{' it closes")
            nodes.append(self.parse_node())
        return nodes

    def parse_node(self) -> Node:
        token = self.take()
        if token.kind is not TokenKind.WORD:
            raise self.fail(token, f"expected a node, found {_describe(token)}",
                            "a node is written 'Type { fields and children }', e.g. 'Cube { width 10 }', "
                            "optionally after 'DEF name'; or 'USE name'")
        if token.text == "USE":
            name = self.take()
            if name.kind is not TokenKind.WORD:
                raise self.fail(name, f"USE needs a name, found {_describe(name)}", "write 'USE name'")
            if name.text not in self.names:
                known = ", ".join(sorted(self.names)) or "none"
                raise self.fail(name, f"USE of '{name.text}', which no DEF before it defines",
                                f"DEF a node with that name earlier in the same file; defined: {known}")
            return self.names[name.text]
        if token.text == "DEF":
            name = self.take()
            if name.kind is not TokenKind.WORD or name.text in ("DEF", "USE"):
                raise self.fail(name, f"DEF needs a name, found {_describe(name)}",
                                "write 'DEF name Type { ... }'; names do not start with a digit")
            type_token = self.take()
            if type_token.kind is not TokenKind.WORD or type_token.text in ("DEF", "USE"):
                raise self.fail(type_token, f"expected a node type after 'DEF {name.text}', "
                                f"found {_describe(type_token)}", "write 'DEF name Type { ... }'")
            node = self.parse_typed(type_token)
            node.def_name = name.text
            self.names[name.text] = node
            return node
        return self.parse_typed(token)

    def parse_typed(self, type_token: Token) -> Node:
        type_name = type_token.text
        brace = self.take()
        if brace.kind is not TokenKind.LBRACE:
            raise self.fail(brace, f"expected '{{' after {type_name}, found {_describe(brace)}",
                            f"a node is written '{type_name} {{ ... }}'")
        spec = NODE_TYPES.get(type_name)
        node = Node(type_name, self.at(type_token), known=spec is not None)
        if spec is None:
            self.skip_body(brace, type_name)
            return node
        while True:
            token = self.peek()
            if token.kind is TokenKind.RBRACE:
                self.take()
                return node
            if token.kind is TokenKind.EOF:
                raise self.unclosed(brace, type_name, token)
            if token.kind is not TokenKind.WORD:
                raise self.fail(token, f"unexpected {_describe(token)} in {type_name}",
                                f"expected a field of {type_name} ({self.field_list(spec)}) or '}}'")
            if token.text in spec.fields:
                self.take()
                self.parse_field(node, token, spec.fields[token.text])
            elif token.text in ("DEF", "USE") or self.peek(1).kind is TokenKind.LBRACE:
                if not spec.group:
                    raise self.fail(token, f"{type_name} cannot have child nodes ('{token.text}')",
                                    f"close {type_name} with '}}' first, or put both in a Separator")
                node.children.append(self.parse_node())
            else:
                extra = " or child nodes" if spec.group else ""
                raise self.fail(token, f"unknown field '{token.text}' in {type_name}",
                                f"{type_name} takes the fields {self.field_list(spec)}{extra}")

    @staticmethod
    def field_list(spec: NodeSpec) -> str:
        return ", ".join(spec.fields) or "none"

    def unclosed(self, brace: Token, what: str, end: Token) -> SceneError:
        return self.fail(brace, f"unbalanced braces: the '{{' of {what} is never closed "
                         f"(the file ends at line {end.line})", f"add the '}}' that closes {what}")

    def skip_body(self, brace: Token, type_name: str) -> None:
        depth = 1
        while depth:
            token = self.take()
            if token.kind is TokenKind.EOF:
                raise self.unclosed(brace, type_name, token)
            depth += {TokenKind.LBRACE: 1, TokenKind.RBRACE: -1}.get(token.kind, 0)

    def number(self, node_type: str, field: str, count: int) -> float:
        token = self.take()
        if token.kind is not TokenKind.NUMBER:
            raise self.fail(token, f"bad number for {node_type}.{field}: expected a number, found "
                            f"{_describe(token)}", f"{node_type}.{field} takes {count} number"
                            f"{'s' if count > 1 else ''}; {NUMBER_HINT}")
        value = float(token.value)  # type: ignore[arg-type]
        if not math.isfinite(value):
            raise self.fail(token, f"bad number for {node_type}.{field}: {token.text} is not finite",
                            NUMBER_HINT)
        return value

    def word(self, node_type: str, field: str, kinds: tuple[TokenKind, ...], what: str) -> str:
        token = self.take()
        if token.kind not in kinds:
            example = '"name.iv"' if what == "a string" else "ALL"
            raise self.fail(token, f"{node_type}.{field} needs {what}, found {_describe(token)}",
                            f"write e.g. '{field} {example}'")
        return str(token.value) if token.kind is TokenKind.STRING else token.text

    def parse_field(self, node: Node, name: Token, kind: str) -> None:
        type_name, field = node.type_name, name.text
        values: tuple
        if kind in _NUMBER_COUNT:
            count = _NUMBER_COUNT[kind]
            values = tuple(self.number(type_name, field, count) for _ in range(count))
            if kind == INT and values[0] != int(values[0]):
                raise self.fail(name, f"{type_name}.{field} must be a whole number, not {values[0]}",
                                "write an integer, e.g. -1")
        elif kind == STRING:
            values = (self.word(type_name, field, (TokenKind.STRING, TokenKind.WORD), "a string"),)
        elif kind == ENUM:
            values = (self.word(type_name, field, (TokenKind.WORD,), "a keyword"),)
        elif kind == BOOL:
            values = (self.word(type_name, field, (TokenKind.WORD, TokenKind.NUMBER), "TRUE or FALSE"),)
        elif kind == BITMASK:
            if self.peek().kind is TokenKind.LPAREN:
                self.take()
                words = [self.word(type_name, field, (TokenKind.WORD,), "a keyword")]
                while self.peek().kind is TokenKind.BAR:
                    self.take()
                    words.append(self.word(type_name, field, (TokenKind.WORD,), "a keyword"))
                close = self.take()
                if close.kind is not TokenKind.RPAREN:
                    raise self.fail(close, f"expected ')' or '|' in {type_name}.{field}, found "
                                    f"{_describe(close)}", "write e.g. '(SIDES | TOP)'")
                values = tuple(words)
            else:
                values = (self.word(type_name, field, (TokenKind.WORD,), "a keyword"),)
        else:  # MF_VEC3, MF_INT: one value, or [v, v, ...]
            per_value = 3 if kind == MF_VEC3 else 1
            numbers: list[float] = []
            if self.peek().kind is TokenKind.LBRACKET:
                bracket = self.take()
                while self.peek().kind is not TokenKind.RBRACKET:
                    if self.peek().kind in (TokenKind.EOF, TokenKind.RBRACE):
                        raise self.fail(bracket, f"unbalanced brackets: the '[' of {type_name}.{field} "
                                        "is never closed", "add the ']' that ends the list")
                    numbers.extend(self.number(type_name, field, per_value) for _ in range(per_value))
                    if self.peek().kind is TokenKind.COMMA:
                        self.take()
                self.take()
            else:
                numbers.extend(self.number(type_name, field, per_value) for _ in range(per_value))
            if kind == MF_INT and any(v != int(v) for v in numbers):
                raise self.fail(name, f"{type_name}.{field} takes whole numbers", "write integers")
            values = tuple(numbers)
        if field in node.fields:
            logger.warning("%s: %s.%s is given twice; the last value counts", self.at(name), type_name, field)
        node.fields[field] = Field(field, values, self.at(name))


def parse(text: str, source: str = "<string>", base_dir: pathlib.Path | None = None) -> list[Node]:
    """The top-level nodes of Inventor `text` (header checked, names resolved).

    Raises:
        SceneError: with the place of the first problem and a hint.
    """
    check_header(text, source)
    parser = _Parser(tokenize(text, source), source, base_dir or pathlib.Path.cwd())
    return parser.parse_file()


# ------------------------------------------------------------------------------ geometry

#: Sarathi's cylinder axis (z) onto Inventor's (y): a -90 degree turn about x, exact.
CYLINDER_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def translation_matrix(xyz) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = xyz
    return m


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """4x4 rotation by `angle` (rad) about `axis` (any length; zero: identity, as Inventor)."""
    axis = np.asarray(axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    m = np.eye(4)
    if norm == 0.0:
        return m
    k = axis / norm
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    m[:3, :3] = np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * skew @ skew
    return m


def scale_matrix(factors) -> np.ndarray:
    return np.diag([*map(float, factors), 1.0])


def _orthogonal_columns(a: np.ndarray, pairs: tuple[tuple[int, int], ...]) -> bool:
    norms = np.linalg.norm(a, axis=0)
    return all(abs(float(a[:, i] @ a[:, j])) <= 1e-9 * norms[i] * norms[j] for i, j in pairs)


def _rotation_of(a: np.ndarray, flip_column: int) -> np.ndarray:
    """The rotation of orthogonal columns `a` (normalised); a mirror flips `flip_column`."""
    r = a / np.linalg.norm(a, axis=0)
    if np.linalg.det(r) < 0:
        r[:, flip_column] = -r[:, flip_column]
    return r


def _pose(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = translation
    return pose


_BOX_TRIANGLES = np.array([[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                           [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]])


def _mesh_part(vertices_local_m: np.ndarray, triangles: np.ndarray, matrix: np.ndarray) -> Part:
    """A mesh under any affine `matrix`: vertices carry its linear part, the pose its translation."""
    linear = matrix[:3, :3]
    vertices = vertices_local_m @ linear.T
    if np.linalg.det(linear) < 0:
        triangles = triangles[:, ::-1]
    return Part(Shape.mesh(vertices, np.ascontiguousarray(triangles)), _pose(np.eye(3), matrix[:3, 3]))


# ------------------------------------------------------------------------------ evaluation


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
    obstacle: "_ObstacleBuilder | None" = None

    def copy(self) -> "_State":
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
            "Separator": self.separator, "TransformSeparator": self.transform_separator,
            "Group": self.group, "Switch": self.switch,
            "Translation": self.translation, "Rotation": self.rotation, "RotationXYZ": self.rotation_xyz,
            "Scale": self.scale, "Transform": self.transform, "MatrixTransform": self.matrix_transform,
            "Cube": self.cube, "Cylinder": self.cylinder, "Sphere": self.sphere,
            "Coordinate3": self.coordinate3, "IndexedFaceSet": self.indexed_face_set,
            "File": self.file, "mpkRobot": self.mpk_robot, "mpkObstacle": self.mpk_obstacle,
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
                "replace it by one of those (or a bounding Cube / Cylinder)")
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
                "children count from 0; -1 selects none, -3 all")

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
            raise node.fields["axis"].location.error(f"RotationXYZ.axis '{axis}' is not X, Y or Z",
                                                     "write 'axis X', 'axis Y' or 'axis Z'")
        state.matrix = state.matrix @ axis_angle_matrix(axes[axis], node.value("angle", (0.0,))[0])

    def scale(self, node: Node, state: _State, checked: bool) -> None:
        state.matrix = state.matrix @ scale_matrix(node.value("scaleFactor", (1, 1, 1)))

    def transform(self, node: Node, state: _State, checked: bool) -> None:
        centre = self.length(node.value("center", (0, 0, 0)))
        *axis, angle = node.value("rotation", (0, 0, 1, 0))
        *scale_axis, scale_angle = node.value("scaleOrientation", (0, 0, 1, 0))
        orientation = axis_angle_matrix(scale_axis, scale_angle)
        state.matrix = (state.matrix
                        @ translation_matrix(self.length(node.value("translation", (0, 0, 0))))
                        @ translation_matrix(centre) @ axis_angle_matrix(axis, angle)
                        @ orientation @ scale_matrix(node.value("scaleFactor", (1, 1, 1)))
                        @ orientation.T @ translation_matrix(-centre))

    def matrix_transform(self, node: Node, state: _State, checked: bool) -> None:
        rows = np.asarray(node.value("matrix", tuple(np.eye(4).ravel())), dtype=float).reshape(4, 4)
        if np.any(rows[:3, 3] != 0.0) or rows[3, 3] != 1.0:
            raise node.location.error("MatrixTransform with a projective part cannot place a shape",
                                      "its fourth column must be 0 0 0 1 (Inventor writes the "
                                      "translation in the fourth row)")
        matrix = rows.T.copy()
        matrix[:3, 3] *= self.unit
        state.matrix = state.matrix @ matrix

    # --- shapes

    def dimension(self, node: Node, name: str, default: float) -> float:
        value = node.value(name, (default,))[0]
        if value <= 0:
            where = node.fields[name].location if name in node.fields else node.location
            raise where.error(f"{node.type_name}.{name} must be greater than 0, not {value:g}",
                              "dimensions are full lengths (radii for radius) in millimetres")
        return float(value) * self.unit

    def check_not_flat(self, node: Node, linear: np.ndarray) -> None:
        norms = np.linalg.norm(linear, axis=0)
        if np.min(norms) == 0.0 or abs(np.linalg.det(linear)) <= 1e-12 * float(np.prod(norms)):
            raise node.location.error(f"the transforms before this {node.type_name} flatten it "
                                      "(a scale factor of 0?)",
                                      "every scaleFactor must be non-zero")

    def add(self, part: Part, node: Node, state: _State, checked: bool) -> None:
        if state.obstacle is None:
            logger.info("%s: %s outside every mpkObstacle is not part of the planning scene",
                        node.location, node.type_name)
            return
        (state.obstacle.checked if checked else state.obstacle.visual).append(part)

    def cube(self, node: Node, state: _State, checked: bool) -> None:
        size = np.array([self.dimension(node, "width", 2.0), self.dimension(node, "height", 2.0),
                         self.dimension(node, "depth", 2.0)])
        linear = state.matrix[:3, :3]
        self.check_not_flat(node, linear)
        if _orthogonal_columns(linear, ((0, 1), (0, 2), (1, 2))):
            norms = np.linalg.norm(linear, axis=0)
            part = Part(Shape.box(*(size * norms)), _pose(_rotation_of(linear, 0), state.matrix[:3, 3]))
        else:  # sheared by a non-uniform scale: an exact parallelepiped
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size / 2
            part = _mesh_part(corners, _BOX_TRIANGLES, state.matrix)
        self.add(part, node, state, checked)

    def sphere(self, node: Node, state: _State, checked: bool) -> None:
        radius = self.dimension(node, "radius", 1.0)
        linear = state.matrix[:3, :3]
        self.check_not_flat(node, linear)
        norms = np.linalg.norm(linear, axis=0)
        if not (_orthogonal_columns(linear, ((0, 1), (0, 2), (1, 2)))
                and np.ptp(norms) <= 1e-9 * float(np.max(norms))):
            raise node.location.error(
                "a non-uniform Scale makes this Sphere an ellipsoid, which Sarathi cannot represent",
                "scale spheres by the same factor along x, y and z (or make it a mesh in a YAML scene)")
        part = Part(Shape.sphere(radius * norms[0]), _pose(_rotation_of(linear, 0), state.matrix[:3, 3]))
        self.add(part, node, state, checked)

    def cylinder(self, node: Node, state: _State, checked: bool) -> None:
        radius = self.dimension(node, "radius", 1.0)
        height = self.dimension(node, "height", 2.0)
        parts = set(node.value("parts", ("ALL",)))
        unknown = parts - {"SIDES", "TOP", "BOTTOM", "ALL"}
        if unknown:
            raise node.fields["parts"].location.error(
                f"Cylinder.parts '{' | '.join(sorted(unknown))}' is not SIDES, TOP, BOTTOM or ALL",
                "write e.g. 'parts ALL' or 'parts (SIDES | TOP)'")
        if "ALL" not in parts and parts != {"SIDES", "TOP", "BOTTOM"}:
            logger.warning("%s: Cylinder.parts %s ignored: collision checking uses the solid cylinder",
                           node.location, " | ".join(sorted(parts)))
        linear = state.matrix[:3, :3]
        self.check_not_flat(node, linear)
        norms = np.linalg.norm(linear, axis=0)
        if not (_orthogonal_columns(linear, ((0, 1), (0, 2), (1, 2)))
                and abs(norms[0] - norms[2]) <= 1e-9 * max(norms[0], norms[2])):
            raise node.location.error(
                "a non-uniform Scale makes this Cylinder elliptic or sheared, which Sarathi cannot "
                "represent",
                "scale a cylinder by the same factor across its axis (Inventor's x and z); "
                "scaling along its axis (y) alone is fine")
        # Inventor's y-axis cylinder in the (rotation-only) frame; our z axis onto that y axis
        rotation = _rotation_of(linear, 0) @ CYLINDER_Z_TO_Y
        part = Part(Shape.cylinder(radius * norms[0], height * norms[1]), _pose(rotation, state.matrix[:3, 3]))
        self.add(part, node, state, checked)

    def coordinate3(self, node: Node, state: _State, checked: bool) -> None:
        state.coordinates = np.asarray(node.value("point", (0.0, 0.0, 0.0)), dtype=float).reshape(-1, 3)

    def indexed_face_set(self, node: Node, state: _State, checked: bool) -> None:
        if state.coordinates is None:
            raise node.location.error("IndexedFaceSet without coordinates",
                                      "put a Coordinate3 { point [...] } before it, in the same separator")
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
                    "indices count from 0; -1 ends a face")
            else:
                polygon.append(index)
        if not triangles:
            logger.warning("%s: IndexedFaceSet without faces skipped", node.location)
            return
        part = _mesh_part(points * self.unit, np.array(triangles, dtype=np.int64), state.matrix)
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
                f"names are relative to the directory of the including file ({field.location.base_dir})")
        resolved = path.resolve()
        if resolved in self.include_stack:
            chain = " -> ".join(p.name for p in [*self.include_stack, resolved])
            raise field.location.error(f"recursive include: {chain}",
                                       "a file must not include itself, directly or through others")
        if len(self.include_stack) >= self.options.max_include_depth:
            raise field.location.error(f"includes nested deeper than {self.options.max_include_depth}",
                                       "flatten the chain of included files")
        try:
            text = path.read_text(encoding="utf-8-sig")
        except (OSError, UnicodeDecodeError) as exc:
            raise field.location.error(f"cannot read include file '{name}': {exc}",
                                       "included files are UTF-8 text") from None
        self.include_stack.append(resolved)
        try:
            nodes = parse(text, str(path), resolved.parent)
            self.run(nodes, state, checked)
        except SceneError as exc:
            if exc.source == field.location.source:
                raise
            raise SceneError(f"{exc.reason} (in the file included at {field.location})", exc.hint,
                             source=exc.source, line=exc.line, column=exc.column) from None
        finally:
            self.include_stack.pop()

    def required(self, node: Node, name: str) -> Field:
        if name not in node.fields:
            raise node.location.error(f"{node.type_name} without {name}",
                                      f"write {node.type_name} {{ {name} \"file.iv\" }}")
        return node.fields[name]

    def file(self, node: Node, state: _State, checked: bool) -> None:
        self.include(self.required(node, "name"), state, checked)

    def mpk_include_file(self, node: Node, state: _State, checked: bool) -> None:
        inner = state.copy()
        self.include(self.required(node, "fileName"), inner, checked)
        self.run(node.children, inner, checked)

    def mpk_robot(self, node: Node, state: _State, checked: bool) -> None:
        if state.obstacle is not None:
            raise node.location.error(f"mpkRobot inside the mpkObstacle '{state.obstacle.id}'",
                                      "place mpkRobot outside every mpkObstacle")
        if self.robot_location is not None:
            raise node.location.error(f"a second mpkRobot (the first is at {self.robot_location})",
                                      "a Sarathi scene places one robot; remove one of them")
        *axis, angle = node.value("rotation", (0, 0, 1, 0))
        self.robot_pose = (state.matrix @ translation_matrix(self.length(node.value("translation", (0, 0, 0))))
                           @ axis_angle_matrix(axis, angle))
        self.robot_file = str(node.value("fileName", ("",))[0])
        origin = ROBOT_FILE_ORIGINS.get(pathlib.PurePath(self.robot_file).name)
        if origin is not None:        # the MPK model's origin, expressed in our URDF's base frame
            self.robot_pose = self.robot_pose @ np.linalg.inv(origin)
        self.robot_location = node.location
        if node.children:
            logger.warning("%s: the child nodes of mpkRobot are ignored", node.location)

    def mpk_obstacle(self, node: Node, state: _State, checked: bool) -> None:
        if state.obstacle is not None:
            raise node.location.error(f"mpkObstacle inside the mpkObstacle '{state.obstacle.id}'",
                                      "close the first obstacle before opening the next")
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
            made.append(Obstacle(obstacle_id + ".visual" if builder.checked else obstacle_id,
                                 tuple(builder.visual), False, source))
        if not made:
            logger.warning("%s: mpkObstacle '%s' has no shapes and is left out", node.location, obstacle_id)
        for obstacle in made:
            if obstacle.id in self.obstacle_places:
                raise node.location.error(
                    f"duplicate obstacle id '{obstacle.id}' (also at {self.obstacle_places[obstacle.id]})",
                    "give every mpkObstacle its own DEF name")
            self.obstacle_places[obstacle.id] = node.location
            self.obstacles.append(obstacle)

    def report_skipped(self) -> None:
        if self.skipped:
            listed = ", ".join(f"{name} ({count}, first at {self.first_skipped[name]})"
                               for name, count in sorted(self.skipped.items()))
            logger.warning("skipped node types Sarathi does not read, inside obstacles: %s", listed)


class InventorLoader(SceneLoader):
    """Open Inventor 2.x ASCII / MPK scene files (``.iv``), in millimetres."""

    interface_version = 1
    summary: ClassVar[str] = "Open Inventor 2.x ASCII / MPK scene files (.iv, millimetres)"
    extensions: ClassVar[tuple[str, ...]] = (".iv",)

    def __init__(self, options: InventorOptions | None = None) -> None:
        self.options = options or InventorOptions()

    @classmethod
    def sniff(cls, text: str) -> bool:
        return text.lstrip("\ufeff").startswith("#Inventor")

    def load(self, text: str, source: str, base_dir: pathlib.Path) -> Scene:
        text = text.lstrip("\ufeff")
        evaluator = _Evaluator(self.options)
        own_path = pathlib.Path(source)
        if source and not source.startswith("<") and own_path.is_file():
            evaluator.include_stack.append(own_path.resolve())
        nodes = parse(text, source, pathlib.Path(base_dir))
        evaluator.run(nodes, _State(np.eye(4)), False)
        evaluator.report_skipped()
        return Scene(obstacles=tuple(evaluator.obstacles), robot_pose=evaluator.robot_pose,
                     robot_file=evaluator.robot_file)
