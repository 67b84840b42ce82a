"""Fixtures the robot package's tests share."""

import socket

import pytest


@pytest.fixture
def server():
    """A scripted arm server's UDP socket on loopback (1 s receive timeout)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(1.0)
    yield sock
    sock.close()
