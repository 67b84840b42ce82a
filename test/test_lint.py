"""The checkout passes ruff (lint and format) and mypy, as pyproject.toml configures them.

Each check runs the tool from this venv (``python -m ruff`` / ``python -m mypy``) in the checkout
and fails with the tool's output and the command that fixes or repeats it. The files are the
configuration's: ruff's ``include``, mypy's ``files`` less its ``exclude`` (the pure modules; the
last test holds that list to test_layering's ROS_GLUE). mypy keeps its cache under .sarathi/, so
a second run takes seconds.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

from test_layering import ROOT, ROS_GLUE, _matches, package_modules

TIMEOUT_S = 300


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT_S)


def report(done: subprocess.CompletedProcess[str], fix: str) -> str:
    return f"{' '.join(done.args[2:])} failed (exit {done.returncode}):\n{done.stdout}{done.stderr}\n{fix}"


def test_ruff_lint_is_clean():
    done = run("ruff", "check", "--no-fix", "--output-format", "concise")
    assert done.returncode == 0, report(
        done,
        "fix by hand, or see what `./sarathi exec ruff check --fix` would do "
        "(check its diff: some fixes change meaning)",
    )


def test_ruff_format_is_clean():
    done = run("ruff", "format", "--check")
    assert done.returncode == 0, report(done, "run ./sarathi exec ruff format (the files listed above)")


def test_mypy_is_clean():
    done = run("mypy")
    assert done.returncode == 0, report(done, "repeat with ./sarathi exec mypy (files and settings: pyproject.toml)")


def test_mypy_checks_the_pure_modules():
    """mypy's exclude (pyproject.toml) leaves out exactly the modules ROS_GLUE lets import rclpy."""
    settings = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    assert settings["files"] == ["src/*/sarathi_*"]
    modules = package_modules(ROOT / "src")
    checked = {
        name
        for name, path in modules.items()
        if not any(re.search(rx, path.relative_to(ROOT).as_posix()) for rx in settings["exclude"])
    }
    pure = {name for name in modules if not any(_matches(name, glue) for glue, _ in ROS_GLUE)}
    assert checked == pure, (
        f"excluded but pure: {sorted(pure - checked)}; checked but ROS glue: "
        f"{sorted(checked - pure)}; make [tool.mypy] exclude match ROS_GLUE"
    )
