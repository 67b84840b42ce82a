"""Inventor lexer: takes the text of an ``.iv`` file, gives its tokens (`tokenize`) and checks its header.

Numbers become floats, strings are unescaped, comments are dropped; every token
keeps its 1-based line and column. Problems are `SceneError` with a hint.
"""

from __future__ import annotations

import dataclasses
import enum
import re

from sarathi_planner.scene.errors import SceneError

NUMBER_HINT = "numbers look like 120, -1.57, 0.5 or 1e-3"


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


_PUNCTUATION = {
    "{": TokenKind.LBRACE,
    "}": TokenKind.RBRACE,
    "[": TokenKind.LBRACKET,
    "]": TokenKind.RBRACKET,
    "(": TokenKind.LPAREN,
    ")": TokenKind.RPAREN,
    "|": TokenKind.BAR,
    ",": TokenKind.COMMA,
}
_DELIMITERS = frozenset('{}[](),|"#')
_NUMBER_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_HEX_RE = re.compile(r"[+-]?0[xX][0-9a-fA-F]+")
_NUMBER_START_RE = re.compile(r"[+-]?\.?\d")  # what must be a number ("../x.png" is a word)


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
                raise SceneError(
                    "unterminated string: the '\"' is never closed",
                    source=source,
                    line=start_line,
                    column=start_column,
                    hint='close the string with " on the same or a later line',
                )
            value = "".join(chars)
            tokens.append(Token(TokenKind.STRING, text[i : j + 1], start_line, start_column, value))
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
                    raise SceneError(f"bad number '{word}'", hint=NUMBER_HINT, source=source, line=line, column=column)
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
        raise SceneError(
            "empty file: an Inventor scene needs at least its header line",
            hint=HEADER_HINT,
            source=source,
            line=1,
            column=1,
        )
    first = text.split("\n", 1)[0].rstrip("\r")
    match = _HEADER_RE.match(first)
    if match is None:
        seen = first.strip()[:40]
        what = "a VRML header" if first.startswith("#VRML") else f"'{seen}'" if seen else "an empty line"
        raise SceneError(
            f"missing header: the file starts with {what}, not '#Inventor V2.x ascii'",
            hint=HEADER_HINT,
            source=source,
            line=1,
            column=1,
        )
    if match.group(1) != "2":
        raise SceneError(
            f"unsupported Inventor version V{match.group(1)}.{match.group(2)}",
            hint="Sarathi reads Open Inventor V2.x ASCII files; re-save it as V2.0 ascii",
            source=source,
            line=1,
            column=1,
        )
    if match.group(3) != "ascii":
        raise SceneError(
            f"unsupported Inventor encoding '{match.group(3)}'",
            hint="Sarathi reads ASCII Inventor files only; convert it, e.g. with ivcat, to '#Inventor V2.0 ascii'",
            source=source,
            line=1,
            column=match.start(3) + 1,
        )
