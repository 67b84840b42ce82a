"""The gateway on the simulator: HTTP request latency beside the client library, and the WebSocket stream.

    ./sarathi bench gateway [--calls N] [--stream-s S]

Brings up config/sim.yaml (simulator, every component) with a gateway on a free loopback port, and
measures, in the same run:

- ``GET /v1/jobs`` (answered by the gateway alone: the cost of its HTTP stack), ``GET /v1/status`` and
  ``POST /v1/ik`` (the tcp pose of a configuration off home, seeded there):
  wall time of N calls over one keep-alive HTTP connection, ms; baseline: the same calls through
  the client library (`sarathi_core.client.Sarathi.status()` and `.solve_ik()`), which the gateway
  itself uses. Each after 10 calls of warm-up (discovery, first connections);
- the WebSocket stream ``/v1/stream?topics=joint_states`` for S s while idle: the rate of joint
  states, Hz, and their lag, ms: the time received minus the robot's stamp of the sample.

Targets (issue 17): status and IK p99 <= 20 ms; joint states >= 50 Hz with <= 20 ms lag. Prints a
table, then as the last line one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import pathlib
import socket
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ["ROS_DOMAIN_ID"] = os.environ.setdefault("SARATHI_BENCH_DOMAIN", str(150 + os.getpid() % 50))

from sarathi_core.client import Sarathi, pose  # noqa: E402
from sarathi_sim.ports import free_udp_ports  # noqa: E402
from sarathi_system import System  # noqa: E402

TARGETS = {"p99_ms": 20.0, "joint_state_rate_hz": 50.0, "joint_state_lag_ms": 20.0}
OFF_HOME = [0.3, -1.3, 1.4, 0.1, 1.2, 0.2]  # rad
WARMUP = 10


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def config(port: int) -> str:
    """config/sim.yaml on free ports, with a gateway."""
    arm, hand = free_udp_ports(2)
    text = (ROOT / "config" / "sim.yaml").read_text()
    for old, new in (("49152", str(arm)), ("49153", str(hand)), ("config/scenes/", f"{ROOT}/config/scenes/")):
        assert old in text, f"config/sim.yaml changed: no {old!r}"
        text = text.replace(old, new)
    if "  gateway:" not in text:
        text += "  gateway:\n"
    text = text.replace("  gateway:\n", f"  gateway:\n    parameters: {{port: {port}}}\n", 1)
    return text.replace("name: sim", "name: bench-gateway")


def percentiles(samples_s: list[float]) -> tuple[float, float]:
    ms = np.array(samples_s) * 1e3
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99))


def timed(call, count: int) -> list[float]:
    for _ in range(WARMUP):
        call()
    out = []
    for _ in range(count):
        began = time.perf_counter()
        call()
        out.append(time.perf_counter() - began)
    return out


class Http:
    """One keep-alive connection."""

    def __init__(self, port: int) -> None:
        self.connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)

    def __call__(self, method: str, path: str, body=None):
        data = json.dumps(body) if body is not None else None
        self.connection.request(method, path, body=data, headers={"Content-Type": "application/json"})
        response = self.connection.getresponse()
        answer = json.loads(response.read())
        if response.status != 200:
            raise RuntimeError(f"{method} {path}: {response.status} {answer}")
        return answer


def stream(port: int, seconds: float) -> list[tuple[float, float]]:
    """(received, stamp) of every joint state on the WebSocket within `seconds`, s."""
    from websockets.sync.client import connect

    got: list[tuple[float, float]] = []
    with connect(f"ws://127.0.0.1:{port}/v1/stream?topics=joint_states") as ws:
        ws.recv(timeout=10.0)  # the first: the stream runs
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                text = ws.recv(timeout=1.0)
            except TimeoutError:
                continue
            received = time.time()
            got.append((received, json.loads(text)["stamp_s"]))
    return got


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=200, help="calls of each kind")
    parser.add_argument("--stream-s", type=float, default=10.0, help="seconds of the joint-state stream")
    args = parser.parse_args()
    workdir = pathlib.Path(tempfile.mkdtemp(prefix="sarathi-bench-gateway-"))
    env = dict(os.environ, SARATHI_STATE_DIR=str(workdir / "state"))
    port = free_tcp_port()
    system = System(config(port), workdir, env)
    figures: dict = {"calls": args.calls}
    try:
        system.start()
        http_ = Http(port)
        with Sarathi(timeout_s=20.0) as sarathi:
            tcp = sarathi.solve_fk(OFF_HOME)
            target = pose(tcp.xyz.tolist(), tcp.quat_xyzw.tolist())
            ik_body = {"xyz_m": tcp.xyz.tolist(), "quat_xyzw": tcp.quat_xyzw.tolist(), "seed_rad": OFF_HOME}
            rows = {
                "jobs_http": timed(lambda: http_("GET", "/v1/jobs"), args.calls),
                "status_http": timed(lambda: http_("GET", "/v1/status"), args.calls),
                "status_client": timed(sarathi.status, args.calls),
                "ik_http": timed(lambda: http_("POST", "/v1/ik", ik_body), args.calls),
                "ik_client": timed(lambda: sarathi.solve_ik(target, seed=OFF_HOME), args.calls),
            }
        got = stream(port, args.stream_s)
    finally:
        system.stop()
    for name, samples in rows.items():
        p50, p99 = percentiles(samples)
        figures[f"{name}_p50_ms"], figures[f"{name}_p99_ms"] = round(p50, 2), round(p99, 2)
    span_s = got[-1][0] - got[0][0] if len(got) > 1 else float("nan")
    figures["joint_state_rate_hz"] = round((len(got) - 1) / span_s, 1)
    lag_p50, lag_p99 = percentiles([r - s for r, s in got])
    figures["joint_state_lag_p50_ms"], figures["joint_state_lag_p99_ms"] = round(lag_p50, 2), round(lag_p99, 2)
    figures["stream_s"] = args.stream_s
    figures["load_average_1min"] = round(os.getloadavg()[0], 2)

    print(
        f"\ngateway on the simulator (config/sim.yaml + gateway), {args.calls} calls each after {WARMUP} warm-up;"
        f" load average {figures['load_average_1min']:.1f} at the end"
    )
    print(f"{'request':<24}{'gateway p50':>12}{'p99':>11}{'client p50':>12}{'p99':>11}   target p99")
    for what, key in (("GET /v1/jobs (no ROS)", "jobs"), ("GET /v1/status", "status"), ("POST /v1/ik", "ik")):
        client = (
            f"{figures[f'{key}_client_p50_ms']:>9.2f} ms{figures[f'{key}_client_p99_ms']:>8.2f} ms"
            if f"{key}_client_p50_ms" in figures
            else f"{'-':>12}{'-':>11}"
        )
        print(
            f"{what:<24}{figures[f'{key}_http_p50_ms']:>9.2f} ms{figures[f'{key}_http_p99_ms']:>8.2f} ms{client}"
            f"   <= {TARGETS['p99_ms']:.0f} ms (gateway)"
        )
    print(
        f"{'WebSocket joint states':<24}{figures['joint_state_rate_hz']:>9.1f} Hz"
        f"   lag p50 {lag_p50:.2f} ms, p99 {lag_p99:.2f} ms"
        f"   target >= {TARGETS['joint_state_rate_hz']:.0f} Hz, lag <= {TARGETS['joint_state_lag_ms']:.0f} ms"
    )
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
