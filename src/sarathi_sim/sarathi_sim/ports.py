"""Free UDP ports on 127.0.0.1 for simulators started by tests and benchmarks.

A port found by binding to port 0 and closing is an *ephemeral* port: until the simulator binds it, the
kernel may hand it to any other socket bound to port 0 (every DDS participant opens a few), and the
simulator then fails with "Address already in use". The ports given here lie below the kernel's
ephemeral range, where nothing is assigned on its own, and are chosen at random so that concurrent
test processes do not meet.
"""

from __future__ import annotations

import random
import socket

_LOWEST = 20000  # above the registered services most machines run


def _ephemeral_low() -> int:
    try:
        with open("/proc/sys/net/ipv4/ip_local_port_range") as file:
            return int(file.read().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768


def free_udp_ports(count: int) -> list[int]:
    """`count` distinct UDP ports, each free on 127.0.0.1 now and outside the ephemeral range."""
    high = _ephemeral_low()
    low = _LOWEST if high - _LOWEST > 1000 else 1024
    ports: list[int] = []
    while len(ports) < count:
        port = random.randrange(low, high)
        if port in ports:
            continue
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            try:
                sock.bind(("127.0.0.1", port))
            except OSError:
                continue
        ports.append(port)
    return ports


def free_udp_port() -> int:
    """One UDP port as :func:`free_udp_ports` gives them."""
    return free_udp_ports(1)[0]
