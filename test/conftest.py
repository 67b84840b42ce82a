"""Fixtures of the system tests (helpers live in sarathi_system.py)."""

from __future__ import annotations

import os

import pytest

from robot_client import Client
from sarathi_system import System


@pytest.fixture
def env(tmp_path):
    environment = dict(os.environ)
    environment["SARATHI_STATE_DIR"] = str(tmp_path / "state")
    return environment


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
