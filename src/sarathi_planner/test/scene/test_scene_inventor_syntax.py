"""Inventor tokenizer, header and parser, and every syntax error with its line and column."""

import pytest

from sarathi_core.framework.errors import ErrorCode
from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.inventor import TokenKind, parse, tokenize

HEADER = "#Inventor V2.0 ascii\n"


def kinds(text):
    return [(t.kind, t.text) for t in tokenize(text)]


def raises_at(line, column, call, *args, **kwargs):
    with pytest.raises(SceneError) as caught:
        call(*args, **kwargs)
    error = caught.value
    assert error.code == ErrorCode.INVALID_SCENE
    assert (error.line, error.column) == (line, column), str(error)
    assert error.hint, "every scene error has a hint"
    assert f":{line}:{column}: " in error.message
    return error


def test_tokens_punctuation_words_numbers_strings():
    tokens = tokenize('DEF a Cube { width 1.5e2 } [1, -2] (SIDES | TOP) "x y.iv"')
    assert [t.kind for t in tokens] == [
        TokenKind.WORD,
        TokenKind.WORD,
        TokenKind.WORD,
        TokenKind.LBRACE,
        TokenKind.WORD,
        TokenKind.NUMBER,
        TokenKind.RBRACE,
        TokenKind.LBRACKET,
        TokenKind.NUMBER,
        TokenKind.COMMA,
        TokenKind.NUMBER,
        TokenKind.RBRACKET,
        TokenKind.LPAREN,
        TokenKind.WORD,
        TokenKind.BAR,
        TokenKind.WORD,
        TokenKind.RPAREN,
        TokenKind.STRING,
        TokenKind.EOF,
    ]
    assert tokens[5].value == 150.0 and tokens[10].value == -2.0
    assert tokens[17].value == "x y.iv"


@pytest.mark.parametrize(
    "text, value",
    [("120", 120.0), ("-1.57", -1.57), ("+.5", 0.5), ("1e-3", 0.001), ("2.5E+2", 250.0), ("7.", 7.0), ("0x1F", 31.0)],
)
def test_numbers(text, value):
    token = tokenize(text)[0]
    assert token.kind is TokenKind.NUMBER and token.value == value


def test_comments_run_to_the_end_of_the_line_and_positions_are_counted():
    tokens = tokenize("#Inventor V2.0 ascii\n  Cube { # width 3 }\n\twidth 4 }\n")
    assert [(t.text, t.line, t.column) for t in tokens[:-1]] == [
        ("Cube", 2, 3),
        ("{", 2, 8),
        ("width", 3, 2),
        ("4", 3, 8),
        ("}", 3, 10),
    ]


def test_strings_with_escapes_and_hashes_and_newlines():
    tokens = tokenize('"a \\"b\\" # c"\n"two\nlines" x')
    assert tokens[0].value == 'a "b" # c'
    assert tokens[1].value == "two\nlines" and (tokens[1].line, tokens[1].column) == (2, 1)
    assert (tokens[2].line, tokens[2].column) == (3, 8)


def test_bad_number_in_the_tokenizer():
    error = raises_at(4, 10, parse, HEADER + "Cube {\n  width 120\n  height 12x0 }\n", "s.iv")
    assert "bad number '12x0'" in error.message and error.source == "s.iv"
    raises_at(1, 7, tokenize, "width 1.2.3")
    raises_at(1, 1, tokenize, "-.5x")
    assert [t.kind for t in tokenize("../tex.png - +")][:3] == [TokenKind.WORD] * 3


def test_bad_number_in_a_field():
    error = raises_at(2, 14, parse, HEADER + "Cube { width abc }")
    assert "Cube.width" in error.message and "'abc'" in error.message


def test_unterminated_string():
    raises_at(2, 13, parse, HEADER + 'File { name "table.iv }\n')


def test_missing_header():
    error = raises_at(1, 1, parse, "Separator { Cube {} }\n", "plain.iv")
    assert "missing header" in error.message and "#Inventor V2.0 ascii" in error.hint


def test_other_headers_are_refused():
    assert "VRML" in raises_at(1, 1, parse, "#VRML V1.0 ascii\nCube {}").message
    assert "version" in raises_at(1, 1, parse, "#Inventor V1.0 ascii\nCube {}").message
    assert "binary" in raises_at(1, 16, parse, "#Inventor V2.1 binary\n").message


def test_empty_file():
    assert "empty file" in raises_at(1, 1, parse, "").message
    assert "empty file" in raises_at(1, 1, parse, "  \n\n").message


def test_header_only_is_an_empty_scene():
    assert parse(HEADER) == []
    assert parse("#Inventor V2.1 ascii   # with a comment\n") == []


def test_unclosed_brace_names_the_open_brace():
    error = raises_at(
        4, 13, parse, HEADER + "Separator {\n  Translation { translation 1 2 3 }\n  Separator {\n  Cube { }\n"
    )
    assert "unbalanced braces" in error.message and "never closed" in error.message


def test_extra_closing_brace():
    error = raises_at(2, 10, parse, HEADER + "Cube { } }\n")
    assert "unbalanced braces" in error.message


def test_unclosed_unknown_node_and_bracket():
    raises_at(2, 10, parse, HEADER + "Material { diffuseColor 1 0 0\n")
    raises_at(2, 21, parse, HEADER + "Coordinate3 { point [ 0 0 0, 1 1 1 }")


def test_unknown_field_lists_the_right_ones():
    error = raises_at(4, 5, parse, HEADER + "Cube {\n    width 1\n    widht 2\n}")
    assert "unknown field 'widht' in Cube" in error.message
    assert "width, height, depth" in error.hint


def test_shapes_cannot_have_children():
    error = raises_at(2, 8, parse, HEADER + "Cube { Sphere {} }")
    assert "cannot have child nodes" in error.message


def test_use_of_an_undefined_name():
    error = raises_at(2, 17, parse, HEADER + "Separator { USE nothing }")
    assert "nothing" in error.message


def test_a_node_needs_braces():
    raises_at(2, 6, parse, HEADER + "Cube width 1")
    raises_at(2, 1, parse, HEADER + "120")


def test_tree_fields_children_def_use_and_skipped_nodes():
    nodes = parse(
        HEADER
        + """
DEF thing Separator {
    renderCaching ON
    Material { diffuseColor [1 0 0, 0 1 0] ambientColor 0 0 0 Inner { x { } } }
    DEF c Cylinder { parts (SIDES | TOP) radius 3 height 4 }
    Transform { translation 1 2 3 rotation 0 0 1 0.5 }
    USE c
    File { name "sub dir/a.iv" }
}
""",
        "t.iv",
    )
    (top,) = nodes
    assert top.type_name == "Separator" and top.def_name == "thing"
    assert top.fields["renderCaching"].values == ("ON",)
    material, cylinder, transform, again, file = top.children
    assert material.type_name == "Material" and not material.known
    assert cylinder.def_name == "c" and again is cylinder
    assert cylinder.fields["parts"].values == ("SIDES", "TOP")
    assert cylinder.fields["radius"].values == (3.0,)
    assert transform.fields["rotation"].values == (0.0, 0.0, 1.0, 0.5)
    assert file.fields["name"].values == ("sub dir/a.iv",)
    assert (cylinder.location.line, cylinder.location.column) == (6, 11)


def test_multiple_value_fields():
    (coords, faces) = parse(
        HEADER + "Coordinate3 { point [0 0 0, 1 0 0, 0 1 0,] }\nIndexedFaceSet { coordIndex [0, 1, 2, -1] }"
    )
    assert coords.fields["point"].values == (0, 0, 0, 1, 0, 0, 0, 1, 0)
    assert faces.fields["coordIndex"].values == (0, 1, 2, -1)
