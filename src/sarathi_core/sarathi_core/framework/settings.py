"""Settings remembered across restarts (thesis 4.2-4, 4.2-5).

Each component keeps the parameters changed at run time in one YAML file under
the state directory, ``$SARATHI_STATE_DIR`` (default ``~/.local/state/sarathi``),
``settings/<node name>.yaml``. On the next start they are applied over the
defaults and the system config.
"""

from __future__ import annotations

import logging
import os
import pathlib
import tempfile
from typing import Any

import yaml

logger = logging.getLogger(__name__)


def state_dir() -> pathlib.Path:
    """The directory Sarathi keeps its state in (created on demand)."""
    explicit = os.environ.get("SARATHI_STATE_DIR")
    if explicit:
        path = pathlib.Path(explicit).expanduser()
    else:
        base = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
        path = pathlib.Path(base) / "sarathi"
    path.mkdir(parents=True, exist_ok=True)
    return path


class SettingsStore:
    """The remembered parameter values of one component, in one YAML file."""

    def __init__(self, path: pathlib.Path) -> None:
        self.path = path
        self._values: dict[str, Any] = {}
        self.load_error: str | None = None
        self._load()

    @classmethod
    def for_component(cls, name: str) -> SettingsStore:
        return cls(state_dir() / "settings" / f"{name}.yaml")

    def _load(self) -> None:
        if not self.path.exists():
            return
        try:
            data = yaml.safe_load(self.path.read_text()) or {}
            if not isinstance(data, dict):
                raise ValueError("top level is not a mapping")
            self._values = {str(k): v for k, v in data.items()}
        except (OSError, ValueError, yaml.YAMLError) as exc:
            # A damaged file must not stop the component: keep it aside, start clean.
            aside = self.path.with_suffix(".yaml.damaged")
            self.load_error = f"settings file {self.path} is unreadable ({exc}); moved to {aside}"
            logger.warning(self.load_error)
            try:
                self.path.replace(aside)
            except OSError:
                pass
            self._values = {}

    @property
    def values(self) -> dict[str, Any]:
        return dict(self._values)

    def remember(self, updates: dict[str, Any]) -> None:
        """Store `updates` (name -> value) and write the file atomically."""
        self._values.update(updates)
        self._write()

    def forget(self, names: list[str] | None = None) -> None:
        """Drop the given names (all if None) from the file."""
        if names is None:
            self._values.clear()
        else:
            for name in names:
                self._values.pop(name, None)
        self._write()

    def _write(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if not self._values:
            self.path.unlink(missing_ok=True)
            return
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=self.path.name, suffix=".tmp")
        with os.fdopen(fd, "w") as handle:
            yaml.safe_dump(self._values, handle, sort_keys=True)
        os.replace(tmp, self.path)
