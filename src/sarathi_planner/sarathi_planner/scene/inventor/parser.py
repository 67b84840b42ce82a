"""Inventor parser: takes the text of an ``.iv`` file, gives its syntax tree (`parse`: a list of `Node`).

The tree keeps the nodes and fields as written (numbers as floats), with the place
of each for messages; ``DEF``/``USE`` are resolved (a USE is the DEF'd `Node`
itself); node types Sarathi does not read are kept as `Node` with ``known`` False
and their bodies skipped. Nothing is evaluated: units, transforms and shapes are
the evaluator's.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import pathlib

from sarathi_planner.scene.errors import SceneError, format_location
from sarathi_planner.scene.inventor.lexer import NUMBER_HINT, Token, TokenKind, check_header, tokenize

logger = logging.getLogger(__name__)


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
    children: list[Node] = dataclasses.field(default_factory=list)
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


_SEPARATOR_FIELDS = {"renderCaching": ENUM, "boundingBoxCaching": ENUM, "renderCulling": ENUM, "pickCulling": ENUM}
NODE_TYPES: dict[str, NodeSpec] = {
    "Separator": NodeSpec(True, _SEPARATOR_FIELDS),
    "TransformSeparator": NodeSpec(True, {}),
    "Group": NodeSpec(True, {}),
    "Switch": NodeSpec(True, {"whichChild": INT}),
    "Translation": NodeSpec(False, {"translation": VEC3}),
    "Rotation": NodeSpec(False, {"rotation": ROTATION}),
    "RotationXYZ": NodeSpec(False, {"axis": ENUM, "angle": FLOAT}),
    "Scale": NodeSpec(False, {"scaleFactor": VEC3}),
    "Transform": NodeSpec(
        False,
        {"translation": VEC3, "rotation": ROTATION, "scaleFactor": VEC3, "scaleOrientation": ROTATION, "center": VEC3},
    ),
    "MatrixTransform": NodeSpec(False, {"matrix": MATRIX}),
    "Cube": NodeSpec(False, {"width": FLOAT, "height": FLOAT, "depth": FLOAT}),
    "Cylinder": NodeSpec(False, {"parts": BITMASK, "radius": FLOAT, "height": FLOAT}),
    "Sphere": NodeSpec(False, {"radius": FLOAT}),
    "Coordinate3": NodeSpec(False, {"point": MF_VEC3}),
    "IndexedFaceSet": NodeSpec(
        False, {"coordIndex": MF_INT, "materialIndex": MF_INT, "normalIndex": MF_INT, "textureCoordIndex": MF_INT}
    ),
    "File": NodeSpec(False, {"name": STRING}),
    "mpkRobot": NodeSpec(True, {"fileName": STRING, "translation": VEC3, "rotation": ROTATION, **_SEPARATOR_FIELDS}),
    "mpkObstacle": NodeSpec(True, dict(_SEPARATOR_FIELDS)),
    "mpkIncludeFile": NodeSpec(True, {"fileName": STRING, **_SEPARATOR_FIELDS}),
}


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
                raise self.fail(
                    self.peek(),
                    "unbalanced braces: '}' without a matching '{'",
                    "remove this '}' or add the '{' it closes",
                )
            nodes.append(self.parse_node())
        return nodes

    def parse_node(self) -> Node:
        token = self.take()
        if token.kind is not TokenKind.WORD:
            raise self.fail(
                token,
                f"expected a node, found {_describe(token)}",
                "a node is written 'Type { fields and children }', e.g. 'Cube { width 10 }', "
                "optionally after 'DEF name'; or 'USE name'",
            )
        if token.text == "USE":
            name = self.take()
            if name.kind is not TokenKind.WORD:
                raise self.fail(name, f"USE needs a name, found {_describe(name)}", "write 'USE name'")
            if name.text not in self.names:
                known = ", ".join(sorted(self.names)) or "none"
                raise self.fail(
                    name,
                    f"USE of '{name.text}', which no DEF before it defines",
                    f"DEF a node with that name earlier in the same file; defined: {known}",
                )
            return self.names[name.text]
        if token.text == "DEF":
            name = self.take()
            if name.kind is not TokenKind.WORD or name.text in ("DEF", "USE"):
                raise self.fail(
                    name,
                    f"DEF needs a name, found {_describe(name)}",
                    "write 'DEF name Type { ... }'; names do not start with a digit",
                )
            type_token = self.take()
            if type_token.kind is not TokenKind.WORD or type_token.text in ("DEF", "USE"):
                raise self.fail(
                    type_token,
                    f"expected a node type after 'DEF {name.text}', found {_describe(type_token)}",
                    "write 'DEF name Type { ... }'",
                )
            node = self.parse_typed(type_token)
            node.def_name = name.text
            self.names[name.text] = node
            return node
        return self.parse_typed(token)

    def parse_typed(self, type_token: Token) -> Node:
        type_name = type_token.text
        brace = self.take()
        if brace.kind is not TokenKind.LBRACE:
            raise self.fail(
                brace,
                f"expected '{{' after {type_name}, found {_describe(brace)}",
                f"a node is written '{type_name} {{ ... }}'",
            )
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
                raise self.fail(
                    token,
                    f"unexpected {_describe(token)} in {type_name}",
                    f"expected a field of {type_name} ({self.field_list(spec)}) or '}}'",
                )
            if token.text in spec.fields:
                self.take()
                self.parse_field(node, token, spec.fields[token.text])
            elif token.text in ("DEF", "USE") or self.peek(1).kind is TokenKind.LBRACE:
                if not spec.group:
                    raise self.fail(
                        token,
                        f"{type_name} cannot have child nodes ('{token.text}')",
                        f"close {type_name} with '}}' first, or put both in a Separator",
                    )
                node.children.append(self.parse_node())
            else:
                extra = " or child nodes" if spec.group else ""
                raise self.fail(
                    token,
                    f"unknown field '{token.text}' in {type_name}",
                    f"{type_name} takes the fields {self.field_list(spec)}{extra}",
                )

    @staticmethod
    def field_list(spec: NodeSpec) -> str:
        return ", ".join(spec.fields) or "none"

    def unclosed(self, brace: Token, what: str, end: Token) -> SceneError:
        return self.fail(
            brace,
            f"unbalanced braces: the '{{' of {what} is never closed (the file ends at line {end.line})",
            f"add the '}}' that closes {what}",
        )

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
            raise self.fail(
                token,
                f"bad number for {node_type}.{field}: expected a number, found {_describe(token)}",
                f"{node_type}.{field} takes {count} number{'s' if count > 1 else ''}; {NUMBER_HINT}",
            )
        value = float(token.value)  # type: ignore[arg-type]
        if not math.isfinite(value):
            raise self.fail(token, f"bad number for {node_type}.{field}: {token.text} is not finite", NUMBER_HINT)
        return value

    def word(self, node_type: str, field: str, kinds: tuple[TokenKind, ...], what: str) -> str:
        token = self.take()
        if token.kind not in kinds:
            example = '"name.iv"' if what == "a string" else "ALL"
            raise self.fail(
                token, f"{node_type}.{field} needs {what}, found {_describe(token)}", f"write e.g. '{field} {example}'"
            )
        return str(token.value) if token.kind is TokenKind.STRING else token.text

    def parse_field(self, node: Node, name: Token, kind: str) -> None:
        type_name, field = node.type_name, name.text
        values: tuple
        if kind in _NUMBER_COUNT:
            count = _NUMBER_COUNT[kind]
            values = tuple(self.number(type_name, field, count) for _ in range(count))
            if kind == INT and values[0] != int(values[0]):
                raise self.fail(
                    name, f"{type_name}.{field} must be a whole number, not {values[0]}", "write an integer, e.g. -1"
                )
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
                    raise self.fail(
                        close,
                        f"expected ')' or '|' in {type_name}.{field}, found {_describe(close)}",
                        "write e.g. '(SIDES | TOP)'",
                    )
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
                        raise self.fail(
                            bracket,
                            f"unbalanced brackets: the '[' of {type_name}.{field} is never closed",
                            "add the ']' that ends the list",
                        )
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
