"""Test-wide environment: loopback only, a DDS domain and a state directory of our own."""

import os
import pathlib
import tempfile

# Before anything imports rclpy: nothing may leave loopback, and parallel runs must not meet.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(pathlib.Path(__file__).parent / "config" / "fastdds.xml"))
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["SARATHI_STATE_DIR"] = tempfile.mkdtemp(prefix="sarathi-test-state-")
os.environ.setdefault("SARATHI_ROOT", str(pathlib.Path(__file__).parent))
