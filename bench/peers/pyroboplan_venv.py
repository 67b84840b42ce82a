"""The pyroboplan peer's virtual environment, and running the peer in it.

pyroboplan 1.3.1 pins Pinocchio 4.0.0, older than the main venv's, so the peer
(`pyroboplan_peer.py`) runs in a venv of its own at ``ROOT/.bench/pyroboplan-venv``,
with exactly the packages of ``pyroboplan-requirements.txt`` beside this file. This
module uses the standard library only, so the main venv's benchmarks can import it:

    python = ensure_venv(root)                      # first call ~1 min, later ones instant
    result = run_peer(root, problem_file, result_file, timeout_s=120.0)

The problem and result JSON formats are described in `pyroboplan_peer.py`.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REQUIREMENTS = HERE / "pyroboplan-requirements.txt"
PEER_SCRIPT = HERE / "pyroboplan_peer.py"
#: written last into the venv: the requirement set it was built with
STAMP_NAME = "sarathi-requirements.stamp"
#: variables of Sarathi's environment that would leak its packages and libraries into the peer
_LEAKY_VARIABLES = ("PYTHONPATH", "PYTHONHOME", "LD_LIBRARY_PATH", "VIRTUAL_ENV", "VIRTUAL_ENV_PROMPT")


class PeerError(RuntimeError):
    """The peer venv could not be made, or the peer failed; the message has its stderr."""


def venv_dir(root: Path) -> Path:
    """Where the peer venv lives for the checkout at ``root``."""
    return Path(root).resolve() / ".bench" / "pyroboplan-venv"


def _venv_python(venv: Path) -> Path:
    return venv / "bin" / "python"


def _base_python() -> str:
    """The interpreter the peer venv is made from: the base of the running one (the main
    venv's own python would do too, but its base keeps the two venvs independent)."""
    if sys.prefix == sys.base_prefix:
        return sys.executable
    base = getattr(sys, "_base_executable", "")
    if base and Path(base).exists():
        return base
    candidate = Path(sys.base_prefix) / "bin" / "python3"
    return str(candidate) if candidate.exists() else (shutil.which("python3") or sys.executable)


def _clean_environment() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in _LEAKY_VARIABLES}
    env["PYTHONNOUSERSITE"] = "1"
    return env


def _run(command: list[str], what: str) -> None:
    done = subprocess.run(command, capture_output=True, text=True, env=_clean_environment(), check=False)
    if done.returncode != 0:
        raise PeerError(f"{what} failed (exit {done.returncode}):\n{done.stdout[-4000:]}{done.stderr[-4000:]}")


def ensure_venv(root: Path) -> Path:
    """Make the peer venv if it is missing or was built from other requirements; return
    the path of its python.

    Raises:
        PeerError: venv creation or ``pip install`` failed (its output is in the message).
    """
    venv = venv_dir(root)
    python = _venv_python(venv)
    wanted = REQUIREMENTS.read_text()
    stamp = venv / STAMP_NAME
    if python.exists() and stamp.exists() and stamp.read_text() == wanted:
        return python

    print("setting up the pyroboplan peer venv (first run only)...", file=sys.stderr, flush=True)
    began = time.monotonic()
    if venv.exists():
        shutil.rmtree(venv)  # stale or half-built: start again from nothing
    venv.parent.mkdir(parents=True, exist_ok=True)
    _run([_base_python(), "-m", "venv", str(venv)], f"creating {venv}")
    print(f"  installing {REQUIREMENTS.name} into {venv} ...", file=sys.stderr, flush=True)
    _run(
        [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r", str(REQUIREMENTS)],
        "pip install of the pyroboplan peer requirements",
    )
    _run([str(python), "-c", "import pyroboplan.planning.rrt, pinocchio"], "importing pyroboplan in the peer venv")
    stamp.write_text(wanted)
    print(f"  pyroboplan peer venv ready in {time.monotonic() - began:.0f} s", file=sys.stderr, flush=True)
    return python


def run_peer(root: Path, problem_file: Path, result_file: Path, timeout_s: float) -> dict:
    """Run the pyroboplan peer on ``problem_file`` (making its venv first if needed) and
    return the parsed result JSON it wrote to ``result_file``.

    Args:
        root: the checkout (the venv lives under ``root/.bench``).
        problem_file: the problem JSON.
        result_file: where the peer writes its result JSON (overwritten).
        timeout_s: wall-clock limit for the whole peer run (model loading and every
            problem), s; the venv setup is not counted.

    Raises:
        PeerError: the venv could not be made, the peer exited non-zero or ran out of
            time, or wrote no valid result (the peer's stderr is in the message).
    """
    python = ensure_venv(root)
    result_file = Path(result_file)
    result_file.unlink(missing_ok=True)
    command = [str(python), "-I", str(PEER_SCRIPT), str(problem_file), str(result_file)]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, env=_clean_environment(), timeout=timeout_s, check=False
        )
    except subprocess.TimeoutExpired as exc:
        stderr = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else (exc.stderr or "")
        raise PeerError(f"pyroboplan peer ran out of its {timeout_s:g} s; its stderr ends:\n{stderr[-4000:]}") from exc
    if done.returncode != 0:
        raise PeerError(f"pyroboplan peer failed (exit {done.returncode}); its stderr ends:\n{done.stderr[-4000:]}")
    try:
        return json.loads(result_file.read_text())
    except (OSError, ValueError) as exc:
        raise PeerError(
            f"pyroboplan peer wrote no valid result to {result_file} ({exc}); its stderr ends:\n{done.stderr[-4000:]}"
        ) from exc
