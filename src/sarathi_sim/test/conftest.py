"""Fixtures of the simulator's core tests: stepped simulators and raw UDP clients, closed after each test."""

from __future__ import annotations

import pytest

from sarathi_sim.simulator import Simulator, SimulatorOptions
from sim_testing import TEST_URDF, UdpClient


@pytest.fixture
def make_sim():
    """Build simulators of the test robot on free ports; all closed after the test."""
    made: list[Simulator] = []

    def make(**overrides) -> Simulator:
        options = dict(urdf=str(TEST_URDF), arm_port=0, hand_port=0)
        options.update(overrides)
        simulator = Simulator(SimulatorOptions(**options))
        made.append(simulator)
        return simulator

    yield make
    for simulator in made:
        simulator.close()


@pytest.fixture
def make_client():
    made: list[UdpClient] = []

    def make(port: int, timeout_s: float = 0.5) -> UdpClient:
        client = UdpClient(port, timeout_s)
        made.append(client)
        return client

    yield make
    for client in made:
        client.close()
