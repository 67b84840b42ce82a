"""Fixtures of the system tests (helpers live in sarathi_system.py)."""

from __future__ import annotations

import os
import pathlib

import pytest

from robot_client import Client
from sarathi_system import System


@pytest.fixture
def env(tmp_path):
    environment = dict(os.environ)
    environment["SARATHI_STATE_DIR"] = str(tmp_path / "state")
    return environment


#: the last lines of each component's log shown under a failed system test
LOG_TAIL_LINES = 40


def component_logs(state_dir: pathlib.Path) -> str:
    """The tail of every component log under `state_dir`."""
    parts = []
    for log in sorted((state_dir / "logs").glob("*/*.log")):
        lines = log.read_text(errors="replace").splitlines()[-LOG_TAIL_LINES:]
        parts.append(f"== {log.parent.name}/{log.name} (last {len(lines)} lines)\n" + "\n".join(lines))
    return "\n".join(parts)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    """A failed system test's report carries the tail of its components' logs (CI shows them)."""
    report = yield
    environment = getattr(item, "funcargs", {}).get("env")
    if report.when == "call" and report.failed and "system" in item.fixturenames and environment:
        logs = component_logs(pathlib.Path(environment["SARATHI_STATE_DIR"]))
        if logs:
            report.sections.append(("component logs", logs))
    return report


@pytest.fixture
def system(tmp_path, env):
    started: list[System] = []

    def start(config_text: str) -> System:
        instance = System(config_text, tmp_path, env)
        started.append(instance)
        instance.start()
        return instance

    yield start
    for instance in started:
        instance.stop()


@pytest.fixture
def client():
    """An rclpy client node of the test's own (see robot_client.Client)."""
    instance = Client()
    yield instance
    instance.close()
