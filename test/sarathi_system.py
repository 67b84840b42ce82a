"""System-test helpers: start a Sarathi system from a config and drive it through the CLI.

(A module of its own, not conftest.py: several conftest modules exist and only one can
be imported by that name.)
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

READY_MARK = "components active after"


def cli(*args: str, env: dict | None = None, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Run ``sarathi ARGS`` (the Python CLI) and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "sarathi_core.cli", *args], capture_output=True, text=True, timeout=timeout, env=env
    )


def decode_bag(path: str | os.PathLike) -> dict[str, list]:
    """Every message of the rosbag2 bag at `path` by topic, decoded by rosbags' AnyReader with no
    types but the definitions the bag holds, as any reader of the bag would (checking their hashes)."""
    from rosbags.highlevel import AnyReader

    decoded: dict[str, list] = {}
    with AnyReader([pathlib.Path(path)]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections if c.msgcount}
        for connection, _stamp, raw in reader.messages():
            decoded.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype))
    assert {t: len(m) for t, m in decoded.items()} == counts, "not every message of the bag decodes"
    return decoded


def children_of(pid: int) -> list[int]:
    """PIDs of the live processes whose parent is `pid` (from /proc)."""
    found = []
    for entry in pathlib.Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


class System:
    """``sarathi up --config FILE`` in a subprocess, stopped (and checked) on exit."""

    def __init__(self, config_text: str, workdir: pathlib.Path, env: dict) -> None:
        self.config = workdir / "system.yaml"
        self.config.write_text(config_text)
        self.env = env
        self.output = ""
        self.process: subprocess.Popen | None = None
        self.children: list[int] = []

    def start(self, timeout: float = 60.0) -> str:
        self.process = subprocess.Popen(
            [sys.executable, "-m", "sarathi_core.cli", "up", "--config", str(self.config)],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=self.env,
        )
        deadline = time.monotonic() + timeout
        lines = []
        while time.monotonic() < deadline:
            line = self.process.stdout.readline()
            if not line:
                break
            lines.append(line)
            if READY_MARK in line:
                break
        self.output = "".join(lines)
        assert READY_MARK in self.output, f"system did not come up:\n{self.output}"
        self.children = children_of(self.process.pid)
        return self.output

    def stop(self, sig: int = signal.SIGTERM) -> str:
        if self.process is None:
            return ""
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                rest, _ = self.process.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                rest, _ = self.process.communicate()
            self.output += rest or ""
        for pid in self.children:  # never leave a component behind, even on failure
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        return self.output

    def cli(self, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
        return cli(*args, env=self.env, timeout=timeout)
