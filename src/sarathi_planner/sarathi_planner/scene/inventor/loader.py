"""Inventor loader: the `SceneLoader` plugin for ``.iv`` files; takes a file's text, gives a `Scene`.

Parses the text (`parser.parse`) and evaluates the tree (`evaluator.evaluate`).
"""

from __future__ import annotations

import pathlib
from typing import ClassVar

from sarathi_planner.scene.inventor.evaluator import InventorOptions, evaluate
from sarathi_planner.scene.inventor.parser import parse
from sarathi_planner.scene.loaders import SceneLoader
from sarathi_planner.scene.model import Scene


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
        own_path = pathlib.Path(source)
        is_file = bool(source) and not source.startswith("<") and own_path.is_file()
        nodes = parse(text, source, pathlib.Path(base_dir))
        return evaluate(nodes, self.options, own_path.resolve() if is_file else None)
