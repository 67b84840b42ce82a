"""Nothing Sarathi sends leaves loopback: watch every other interface while a system runs."""

from __future__ import annotations

import os
import socket
import struct
import threading

import pytest

pytestmark = pytest.mark.system

ETH_P_ALL = 0x0003
RTPS_PORTS = range(7400, 7400 + 250 * 233)  # every DDS domain's discovery and user ports


def _interfaces() -> list[str]:
    """Every interface that is up, except loopback."""

    def up(name: str) -> bool:
        try:
            with open(f"/sys/class/net/{name}/operstate") as handle:
                return handle.read().strip() != "down"
        except OSError:
            return True

    return [name for _, name in socket.if_nameindex() if name != "lo" and up(name)]


def _udp_ports(frame: bytes) -> tuple[int, int] | None:
    """(source, destination) port of an Ethernet frame carrying UDP over IPv4 or IPv6."""
    if len(frame) < 14:
        return None
    ethertype = struct.unpack("!H", frame[12:14])[0]
    if ethertype == 0x0800 and len(frame) >= 34:
        header_length = (frame[14] & 0x0F) * 4
        if frame[23] != 17:
            return None
        start = 14 + header_length
    elif ethertype == 0x86DD and len(frame) >= 62:
        if frame[20] != 17:
            return None
        start = 54
    else:
        return None
    return struct.unpack("!HH", frame[start : start + 4])


def test_no_dds_traffic_on_any_interface_but_loopback(system):
    interfaces = _interfaces()
    if not interfaces:
        pytest.skip("this machine has no interface besides loopback")
    try:
        sockets = []
        for name in interfaces:
            sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
            sock.bind((name, 0))
            sock.settimeout(0.2)
            sockets.append(sock)
    except PermissionError:
        pytest.skip("capturing packets needs CAP_NET_RAW (run as root to check loopback confinement)")
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    seen: list[tuple[str, int, int]] = []
    stop = threading.Event()

    def capture(sock: socket.socket, name: str) -> None:
        while not stop.is_set():
            try:
                frame = sock.recv(65535)
            except TimeoutError:
                continue
            except OSError:  # the interface went down: nothing more to see there
                return
            ports = _udp_ports(frame)
            if ports and (ports[0] in RTPS_PORTS or ports[1] in RTPS_PORTS):
                seen.append((name, *ports))

    threads = [threading.Thread(target=capture, args=(s, n), daemon=True) for s, n in zip(sockets, interfaces)]
    for thread in threads:
        thread.start()
    try:
        up = system("components: {event_processor: , path_planner: , motion_controller: }")
        assert up.cli("status").returncode == 0
        assert up.cli("param", "set", "motion_controller", "position_tolerance", "0.02").returncode == 0
        up.stop()
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=2.0)
        for sock in sockets:
            sock.close()
    assert seen == [], f"DDS packets left loopback: {seen[:5]}"
