"""Loopback UDP round trip and cycle timing of the simulator's arm server.

    ./sarathi bench udp [--cycles 2600] [--pings 2000] [--urdf FILE] [--client-priority 40]

Starts the simulator node (real time, 4 ms cycle) in a subprocess, then, as a
protocol client on 127.0.0.1:

(b) cycle timing: registers with ``hello`` and answers every state with
    ``none``; the period error is ``|t_k - t_(k-1) - 4 ms|`` of the moments the
    client receives the states (so it includes the client's own wake-up), side by
    side with what the server measures itself (``~/get_timing``, over every cycle
    since it started);
(a) round trip: from a second socket, pings ``{"cmd":"none"}`` (no ``ipoc``) at
    random moments; the arm server answers a ping at once, from its sleep between
    cycles, with its last state (a protocol client drops that as stale). The time
    from send to answer is the round trip client -> server -> client. Baseline: the
    same pings against a bare Python UDP echo (blocking recvfrom/sendto) in its own
    process.

Prints a table; the last line is one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import random
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))

import numpy as np  # noqa: E402

from sarathi_robot_kuka.protocol import ArmCommand, ArmState  # noqa: E402
from sarathi_sim.ports import free_udp_ports  # noqa: E402
from sarathi_sim.realtime import set_realtime_priority  # noqa: E402
from sarathi_sim.simulator import default_urdf  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
TEST_URDF = ROOT / "src" / "sarathi_sim" / "test" / "data" / "kr5_sdh_test.urdf"
CYCLE_S = 0.004

ECHO_SERVER = """
import socket, sys
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.bind(("127.0.0.1", 0))
print(sock.getsockname()[1], flush=True)
while True:
    data, address = sock.recvfrom(65536)
    sock.sendto(data, address)
"""


def stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.kill(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()


def percentiles(values_s: list[float] | np.ndarray) -> tuple[float, float, float]:
    """(p50, p99, max) in ms."""
    array = np.asarray(values_s) * 1e3
    return float(np.percentile(array, 50)), float(np.percentile(array, 99)), float(array.max())


def connect(arm: socket.socket, server: tuple[str, int], timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    arm.settimeout(0.2)
    while time.monotonic() < deadline:
        arm.sendto(ArmCommand("hello").encode(), server)
        try:
            ArmState.decode(arm.recv(65536))
            return
        except TimeoutError:
            continue
    raise SystemExit("the simulator did not answer (see its log above)")


def measure_cycles(arm: socket.socket, server: tuple[str, int], cycles: int) -> tuple[list[float], int, int]:
    """Answer `cycles` states; (periods s, ipocs missing, worst late count seen)."""
    arm.settimeout(1.0)
    stamps, ipocs, late = [], [], 0
    while len(stamps) < cycles + 1:
        data = arm.recv(65536)
        now = time.perf_counter()
        state = ArmState.decode(data)
        arm.sendto(ArmCommand("none", state.ipoc).encode(), server)
        if ipocs and state.ipoc <= ipocs[-1]:
            continue  # stale
        stamps.append(now)
        ipocs.append(state.ipoc)
        late = max(late, state.late_cycles)
    missing = ipocs[-1] - ipocs[0] + 1 - len(ipocs)
    return list(np.diff(stamps)), missing, late


def measure_pings(
    target: tuple[str, int], count: int, arm: socket.socket | None = None, server: tuple[str, int] | None = None
) -> list[float]:
    """Round trips of `count` pings sent at random moments; keeps answering `arm`'s states meanwhile."""
    pinger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pinger.bind(("127.0.0.1", 0))
    pinger.setblocking(False)
    selector = selectors.SelectSelector()
    selector.register(pinger, selectors.EVENT_READ, "ping")
    if arm is not None:
        arm.setblocking(False)
        selector.register(arm, selectors.EVENT_READ, "arm")
    rng = random.Random(1)
    ping = json.dumps({"cmd": "none"}).encode()
    times, sent_at = [], None
    next_ping = time.perf_counter() + 0.01
    try:
        while len(times) < count:
            now = time.perf_counter()
            if sent_at is None and now >= next_ping:
                sent_at = time.perf_counter()
                pinger.sendto(ping, target)
            timeout = 0.5 if sent_at is not None else max(next_ping - now, 0.0)
            for key, _ in selector.select(timeout):
                if key.data == "ping":
                    pinger.recv(65536)
                    if sent_at is not None:
                        times.append(time.perf_counter() - sent_at)
                        sent_at = None
                        next_ping = time.perf_counter() + rng.uniform(0.0005, 0.0045)  # any phase of the cycle
                else:
                    while True:
                        try:
                            state = ArmState.decode(arm.recv(65536))
                        except BlockingIOError:
                            break
                        arm.sendto(ArmCommand("none", state.ipoc).encode(), server)
            if sent_at is not None and time.perf_counter() - sent_at > 0.5:
                sent_at = None  # lost (should not happen on loopback)
    finally:
        selector.close()
        pinger.close()
        if arm is not None:
            arm.setblocking(True)
    return times


def server_timing(timeout_s: float = 15.0) -> dict:
    import rclpy
    from std_srvs.srv import Trigger

    rclpy.init()
    node = rclpy.create_node("bench_udp")
    try:
        client = node.create_client(Trigger, "/sarathi_sim/simulator/get_timing")
        if not client.wait_for_service(timeout_sec=timeout_s):
            return {}
        future = client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
        return json.loads(future.result().message) if future.done() else {}
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=2600, help="states to time (>= 2500)")
    parser.add_argument("--pings", type=int, default=2000)
    parser.add_argument("--urdf", default="", help="robot description (default: the KR5 + SDH, else the test robot)")
    parser.add_argument(
        "--client-priority", type=int, default=40, help="SCHED_FIFO priority of this client (0: normal scheduling)"
    )
    args = parser.parse_args()
    urdf = pathlib.Path(args.urdf) if args.urdf else default_urdf()
    if not urdf.is_file():
        urdf = TEST_URDF
    arm_port, hand_port = free_udp_ports(2)
    server = ("127.0.0.1", arm_port)
    client_scheduling = "normal scheduling"
    if args.client_priority > 0:
        granted, client_scheduling = set_realtime_priority(args.client_priority)
        if not granted:
            print(f"warning: {client_scheduling}", file=sys.stderr)
            client_scheduling = "normal scheduling"
    log = tempfile.NamedTemporaryFile("w+", prefix="sarathi-bench-udp-", suffix=".log")
    simulator = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sarathi_sim.node",
            "--ros-args",
            "-p",
            f"urdf:={urdf}",
            "-p",
            f"arm_port:={arm_port}",
            "-p",
            f"hand_port:={hand_port}",
            "-p",
            f"cycle_s:={CYCLE_S}",
            "-p",
            "realtime:=true",
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    echo = subprocess.Popen([sys.executable, "-c", ECHO_SERVER], stdout=subprocess.PIPE, text=True)
    arm = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        echo_port = int(echo.stdout.readline())
        arm.bind(("127.0.0.1", 0))
        try:
            connect(arm, server)
        except SystemExit:
            log.seek(0)
            print(log.read(), file=sys.stderr)
            raise
        periods, missing, late = measure_cycles(arm, server, args.cycles)
        rtt = measure_pings(server, args.pings, arm, server)
        baseline = measure_pings(("127.0.0.1", echo_port), args.pings)
        reported = server_timing()
    finally:
        arm.close()
        stop(echo)
        stop(simulator)
    log.seek(0)
    scheduling = next((line.rsplit(", ", 1)[-1] for line in log.read().splitlines() if "simulating" in line), "?")
    log.close()

    errors = np.abs(np.asarray(periods) - CYCLE_S)
    rtt_p50, rtt_p99, rtt_max = percentiles(rtt)
    base_p50, base_p99, base_max = percentiles(baseline)
    err_p50, err_p99, err_max = percentiles(errors)
    print(f"simulator: {urdf.name}, cycle {CYCLE_S * 1e3:g} ms, server {scheduling}; client {client_scheduling}\n")
    print(f"{'(a) UDP round trip on loopback':<44}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{'n':>7}")
    print(
        f"{'arm server ping (answered between cycles)':<44}{rtt_p50:>9.3f}{rtt_p99:>9.3f}{rtt_max:>9.3f}{len(rtt):>7}"
    )
    print(f"{'baseline: bare Python UDP echo':<44}{base_p50:>9.3f}{base_p99:>9.3f}{base_max:>9.3f}{len(baseline):>7}")
    print("target: p99 <= 2 ms\n")
    print(f"{'(b) arm-server cycle period error':<44}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{'cycles':>7}")
    print(f"{'client side (state arrival times)':<44}{err_p50:>9.3f}{err_p99:>9.3f}{err_max:>9.3f}{len(errors):>7}")
    if reported:
        print(
            f"{'server side (~/get_timing, since start)':<44}{reported['error_p50_ms']:>9.3f}"
            f"{reported['error_p99_ms']:>9.3f}{reported['error_max_ms']:>9.3f}{reported['cycles']:>7}"
        )
    else:
        print("server side: ~/get_timing did not answer")
    print(f"states lost: {missing}, worst late count: {late}; target: p99 <= 1 ms at 4 ms\n")
    print(
        json.dumps(
            {
                "rtt_p50_ms": round(rtt_p50, 4),
                "rtt_p99_ms": round(rtt_p99, 4),
                "rtt_max_ms": round(rtt_max, 4),
                "baseline_rtt_p50_ms": round(base_p50, 4),
                "baseline_rtt_p99_ms": round(base_p99, 4),
                "cycle_error_p50_ms": round(err_p50, 4),
                "cycle_error_p99_ms": round(err_p99, 4),
                "cycle_error_max_ms": round(err_max, 4),
                "cycles": len(errors),
                "server_cycle_error_p50_ms": reported.get("error_p50_ms"),
                "server_cycle_error_p99_ms": reported.get("error_p99_ms"),
                "server_cycle_error_max_ms": reported.get("error_max_ms"),
                "server_cycles": reported.get("cycles"),
                "server_overruns": reported.get("overruns"),
                "server_scheduling": reported.get("scheduling", scheduling),
                "client_scheduling": client_scheduling,
                "states_lost": missing,
                "worst_late_cycles": late,
                "meets_target": rtt_p99 <= 2.0 and err_p99 <= 1.0,
            }
        )
    )


if __name__ == "__main__":
    main()
