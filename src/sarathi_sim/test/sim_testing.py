"""Helpers of the simulator's core tests: the test robot, other robots, a raw UDP client."""

from __future__ import annotations

import importlib.metadata
import pathlib
import socket

import pytest

from sarathi_robot_kuka.protocol import ArmCommand, ArmState

#: A simplified KR5 sixx R850 with an SDH hand: the joint names of the real description.
TEST_URDF = pathlib.Path(__file__).parent / "data" / "kr5_sdh_test.urdf"
HOME_RAD = (0.0, -1.5707963, 1.5707963, 0.0, 1.5707963, 0.0)


def example_robot(relative: str) -> pathlib.Path:
    """A URDF of the example-robot-data distribution, or skip the test."""
    try:
        share = importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data"
        )
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    path = pathlib.Path(str(share)) / "robots" / relative
    if not path.is_file():
        pytest.skip(f"example-robot-data has no {relative}")
    return path


class UdpClient:
    """A bare protocol client on 127.0.0.1 (what the robot plugin would be)."""

    def __init__(self, port: int, timeout_s: float = 0.5) -> None:
        self.server = ("127.0.0.1", port)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(timeout_s)

    def send(self, data: bytes) -> None:
        self.socket.sendto(data, self.server)

    def command(self, cmd: str, ipoc: int = 0, **fields) -> None:
        self.send(ArmCommand(cmd, ipoc, **fields).encode())

    def receive(self) -> bytes | None:
        try:
            return self.socket.recv(65536)
        except TimeoutError:
            return None

    def state(self) -> ArmState | None:
        data = self.receive()
        return ArmState.decode(data) if data is not None else None

    def pending(self) -> list[bytes]:
        """Every datagram already waiting, without blocking."""
        timeout = self.socket.gettimeout()
        self.socket.setblocking(False)
        found = []
        try:
            while True:
                found.append(self.socket.recv(65536))
        except BlockingIOError:
            pass
        finally:
            self.socket.settimeout(timeout)
        return found

    def close(self) -> None:
        self.socket.close()
