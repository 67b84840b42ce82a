"""The scene's error: a `SarathiError` with code INVALID_SCENE and the place it refers to."""

from __future__ import annotations

from sarathi_core.framework.errors import ErrorCode, SarathiError


def format_location(source: str, line: int = 0, column: int = 0) -> str:
    """``source:line:column``, leaving out what is unknown (0 or empty)."""
    text = source or ""
    if line > 0:
        text += f":{line}" + (f":{column}" if column > 0 else "")
    return text


class SceneError(SarathiError):
    """A scene file, scene text or scene update that cannot be used.

    The message starts with ``source:line:column:`` when the place is known.

    Attributes:
        reason: the message without the place.
        source: file name (or ``<string>``), "" if none.
        line, column: 1-based; 0 when unknown.
    """

    default_code = ErrorCode.INVALID_SCENE

    def __init__(
        self,
        message: str,
        hint: str = "",
        *,
        source: str = "",
        line: int = 0,
        column: int = 0,
        code: ErrorCode | None = None,
    ) -> None:
        self.reason = message
        self.source = source
        self.line = line
        self.column = column
        where = format_location(source, line, column)
        super().__init__(f"{where}: {message}" if where else message, hint, code)
