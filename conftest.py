"""Test-wide environment: loopback only, a DDS domain and a state directory of our own."""

import os
import pathlib
import tempfile

import pytest

# Before anything imports rclpy: nothing may leave loopback, and parallel runs must not meet.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(pathlib.Path(__file__).parent / "config" / "fastdds.xml"))
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["SARATHI_STATE_DIR"] = tempfile.mkdtemp(prefix="sarathi-test-state-")
os.environ.setdefault("SARATHI_ROOT", str(pathlib.Path(__file__).parent))



@pytest.fixture
def context():
    """A private rclpy context on the test's domain, shut down after the test."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def pytest_sessionfinish(session, exitstatus):
    session.config._sarathi_exit_status = int(exitstatus)


def pytest_unconfigure(config):
    """Leave without the native teardown once pytest has reported: Fast DDS participants that a
    failed test left open can hang in their static destructors at interpreter exit (seen: a pytest
    process idle for 17 minutes after its summary), which would hold CI until its time limit."""
    import sys

    status = getattr(config, "_sarathi_exit_status", None)
    if status is None:
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
