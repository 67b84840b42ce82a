"""Commands other packages add to ``sarathi`` through the entry-point group ``sarathi.cli``.

As ros2cli's verbs: a package registers a `CommandExtension` subclass, e.g.
``plot = sarathi_planner.trajectory_generator.plot_command:PlotCommand``, and the CLI
shows it beside its own commands. The framework's CLI thus uses a package's tools (the
trajectory plots) without importing that package. An extension that fails to load is
left out of the parser with a warning; it cannot break the other commands.
"""

from __future__ import annotations

import abc
import argparse
import importlib.metadata
import sys

GROUP = "sarathi.cli"


class CommandExtension(abc.ABC):
    """One ``sarathi NAME ...`` command. Keep the module light: import heavy things in `run`."""

    #: the command word, and its one-line help
    NAME: str = ""
    HELP: str = ""

    @abc.abstractmethod
    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """Declare the command's arguments on its own sub-parser."""

    @abc.abstractmethod
    def run(self, args: argparse.Namespace) -> int:
        """Do the command; the process's exit code (0 success, 1 failure, 2 usage error)."""


def load_extensions() -> list[CommandExtension]:
    """An instance of every registered command extension that loads, sorted by name."""
    found = []
    for entry in importlib.metadata.entry_points(group=GROUP):
        try:
            cls = entry.load()
            if not (isinstance(cls, type) and issubclass(cls, CommandExtension)):
                raise TypeError(f"{entry.value} is not a CommandExtension")
            found.append(cls())
        except Exception as exc:  # noqa: BLE001 - a broken extension must not break the CLI
            print(
                f"sarathi: warning: the command '{entry.name}' ({entry.value}) is left out: "
                f"{type(exc).__name__}: {exc}",
                file=sys.stderr,
            )
    return sorted(found, key=lambda command: command.NAME)
