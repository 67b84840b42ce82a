"""Scene loader plugins (entry-point group ``sarathi.scene_loaders``) and `load_scene`.

A scene loader turns the text of one scene format into a `Scene` (SI units, 4x4
poses). Sarathi ships two: ``inventor`` (Open Inventor 2.x ASCII / MPK ``.iv``,
thesis appendix B) and ``yaml`` (Sarathi's own format). Any distribution may add
more under the entry-point group::

    [project.entry-points."sarathi.scene_loaders"]
    step = "my_package.step_scene:StepSceneLoader"

`load_scene` chooses the loader by the `format` argument (a loader name or an
extension), else by the file's extension, else by asking each loader whether it
recognises the text's header (`SceneLoader.sniff`).
"""

from __future__ import annotations

import abc
import logging
import os
import pathlib
import re
from collections.abc import Mapping
from typing import ClassVar

from sarathi_core.framework.errors import PluginError
from sarathi_core.framework.plugins import Plugin, discover, load_plugin_class
from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.model import Scene

logger = logging.getLogger(__name__)


class SceneLoader(Plugin):
    """Reads one scene format (group ``sarathi.scene_loaders``).

    Class attributes of a loader:
        extensions: file name endings it reads, lower case with the dot (``(".iv",)``).
    """

    GROUP = "sarathi.scene_loaders"
    INTERFACE_VERSION = 1

    extensions: ClassVar[tuple[str, ...]] = ()

    @classmethod
    @abc.abstractmethod
    def sniff(cls, text: str) -> bool:
        """True if `text` looks like this format (its header or first line); cheap, never raises."""

    @abc.abstractmethod
    def load(self, text: str, source: str, base_dir: pathlib.Path) -> Scene:
        """The scene `text` describes.

        Args:
            text: the whole file.
            source: where it came from (a path, or ``<string>``), for messages.
            base_dir: the directory that relative file names (includes, meshes) start from.

        Raises:
            SceneError: INVALID_SCENE, with source, line, column and a hint.
        """


def builtin_loaders() -> dict[str, type[SceneLoader]]:
    """The loaders that ship with sarathi_planner, by name (available even before installation)."""
    from sarathi_planner.scene.inventor import InventorLoader
    from sarathi_planner.scene.yaml_format import YamlSceneLoader

    return {"inventor": InventorLoader, "yaml": YamlSceneLoader}


def available_loaders() -> dict[str, type[SceneLoader]]:
    """Every loader: the built-in ones, then those registered under `SceneLoader.GROUP`.

    A registered plugin that does not load is logged and left out (a built-in one of
    the same name stays).
    """
    loaders = builtin_loaders()
    for name in discover(SceneLoader.GROUP):
        try:
            cls, _ = load_plugin_class(SceneLoader.GROUP, name, SceneLoader)
        except PluginError as exc:
            logger.warning("scene loader '%s' is left out: %s", name, exc)
            continue
        loaders[name] = cls  # type: ignore[assignment]
    return loaders


def _looks_like_path(value: str) -> bool:
    """A one-line string that names a file, or looks like a file name (``scenes/x.iv``)."""
    if "\n" in value or not value.strip() or len(value) > 4096:
        return False
    if os.path.exists(value):
        return True
    if ": " in value or value.lstrip().startswith(("#", "{", "[")):
        return False
    return re.fullmatch(r"\.[A-Za-z0-9]{1,8}", pathlib.PurePath(value).suffix) is not None


def _choose(
    loaders: Mapping[str, type[SceneLoader]], format: str | None, path: pathlib.Path | None, text: str, source: str
) -> type[SceneLoader]:
    names = ", ".join(sorted(loaders))
    if format:
        wanted = format.lower()
        if wanted in loaders:
            return loaders[wanted]
        dotted = wanted if wanted.startswith(".") else "." + wanted
        for cls in loaders.values():
            if dotted in cls.extensions:
                return cls
        raise SceneError(
            f"unknown scene format '{format}'",
            hint=f"use one of the loaders: {names} (or one of their extensions)",
            source=source,
        )
    if path is not None:
        suffix = "".join(path.suffixes[-1:]).lower()
        for cls in loaders.values():
            if suffix and suffix in cls.extensions:
                return cls
    for cls in loaders.values():
        try:
            if cls.sniff(text):
                return cls
        except Exception:  # a broken plugin's sniff must not stop the others
            logger.warning("scene loader %s failed to sniff %s", cls.__name__, source, exc_info=True)
    if not text.strip():
        raise SceneError(
            "empty file: there is no scene in it",
            source=source,
            hint="an Inventor scene starts with '#Inventor V2.0 ascii'; a YAML scene has an 'obstacles:' list",
        )
    raise SceneError(
        "cannot tell the scene format from the extension or the first line",
        source=source,
        hint=f"pass format= one of {names}; or start an Inventor file with '#Inventor V2.0 ascii'",
    )


def load_scene(
    path_or_text: str | os.PathLike[str],
    format: str | None = None,
    *,
    base_dir: pathlib.Path | None = None,
    loaders: Mapping[str, type[SceneLoader]] | None = None,
) -> Scene:
    """Load a scene from a file or from its text.

    Args:
        path_or_text: a `pathlib.Path` or path string (a string without a newline that
            names an existing file or has an extension), else the scene's text.
        format: a loader name (``inventor``, ``yaml``, ...) or an extension (``.iv``);
            None: by the file's extension, else by the text's header.
        base_dir: where relative names in text (not a file) start; default the
            current directory. For a file: its directory.
        loaders: the loaders to choose from, by name; default `available_loaders()`.

    Raises:
        SceneError: INVALID_SCENE (unreadable file, unknown format, or the loader's error).
    """
    loaders = available_loaders() if loaders is None else loaders
    path: pathlib.Path | None = None
    if isinstance(path_or_text, os.PathLike) or (isinstance(path_or_text, str) and _looks_like_path(path_or_text)):
        path = pathlib.Path(path_or_text)
        source = str(path)
        try:
            text = path.read_text(encoding="utf-8-sig")
        except FileNotFoundError:
            raise SceneError(
                f"no scene file '{path}'",
                source=source,
                hint=f"check the path (relative paths start at {pathlib.Path.cwd()})",
            ) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SceneError(
                f"cannot read scene file '{path}': {exc}", source=source, hint="scene files are UTF-8 text"
            ) from None
        directory = path.resolve().parent
    else:
        text = str(path_or_text)
        source = "<string>"
        directory = (base_dir or pathlib.Path.cwd()).resolve()
    cls = _choose(loaders, format, path, text, source)
    logger.debug("loading %s with %s", source, cls.__name__)
    return cls().load(text, source, directory)
