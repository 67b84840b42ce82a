"""The gateway (HTTP/JSON + WebSocket) against the simulator: the OpenAPI spec, status, FK/IK, a plan
and a move_to with their progress on the WebSocket and the robot arriving, a cancel by DELETE, bad
input answered 4xx with Sarathi's code, message and hint while the system keeps serving, the bind on
127.0.0.1 only, a short schemathesis run, and examples/gateway_client.mjs (Node.js) if node is here."""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

from sarathi_sim.ports import free_udp_ports
from test_move_to import VIA
from test_planning import BEHIND_CYLINDER, ROOT
from test_robot import HOME, sim_config

pytestmark = pytest.mark.system
TOKEN = "test-token-7"
SCENE = ROOT / "config" / "scenes" / "appendix_b" / "kuka_scene.iv"


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def config(arm: int, hand: int, port: int) -> str:
    # the gateway's host is left at its default: the test checks that it is loopback only
    start = ", ".join(str(v) for v in HOME + [0.0] * 7)  # the arm at KUKA's home, the hand open
    return sim_config(
        arm,
        hand,
        name="gateway-test",
        components=(
            f"  path_planner:\n    parameters: {{scene_file: {SCENE}}}\n"
            "  trajectory_generator:\n  interpolator:\n  estimator:\n  motion_controller:\n  command_processor:\n"
            f"  gateway:\n    parameters: {{port: {port}, token: {TOKEN}}}\n"
        ),
    ).replace("max_late_cycles:=100]", f'max_late_cycles:=100, -p, "initial_position_rad:=[{start}]"]')


class Http:
    def __init__(self, port: int, token: str = TOKEN) -> None:
        self.base, self.token = f"http://127.0.0.1:{port}", token

    def __call__(
        self,
        method: str,
        path: str,
        body=None,
        raw: bytes | None = None,
        token: str | None = None,
        timeout: float = 30.0,
    ) -> tuple[int, dict | list]:
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        headers = {"Content-Type": "application/json"}
        token = self.token if token is None else token
        if token:
            headers["Authorization"] = f"Bearer {token}"
        request = urllib.request.Request(self.base + path, data=data, method=method, headers=headers)
        try:
            with urllib.request.urlopen(request, timeout=timeout) as response:
                return response.status, json.loads(response.read() or b"null")
        except urllib.error.HTTPError as error:
            return error.code, json.loads(error.read() or b"null")

    def ok(self, method: str, path: str, body=None, status: int = 200):
        code, answer = self(method, path, body)
        assert code == status, (method, path, code, answer)
        return answer

    def wait_job(self, job_id: str, timeout_s: float = 60.0) -> dict:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            job = self.ok("GET", f"/v1/jobs/{job_id}")
            if job["state"] != "running":
                return job
            time.sleep(0.1)
        raise AssertionError(f"job {job_id} still running after {timeout_s} s")


class Stream:
    """The WebSocket stream in a thread: every message it got, by type."""

    def __init__(self, port: int, topics: str) -> None:
        from websockets.sync.client import connect

        self.messages: dict[str, list] = {}
        self._url = f"ws://127.0.0.1:{port}/v1/stream?topics={topics}&token={TOKEN}"
        self._connect, self._socket, self._ready = connect, None, threading.Event()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()
        assert self._ready.wait(10.0), "the WebSocket did not connect"

    def _read(self) -> None:
        with self._connect(self._url) as socket_:
            self._socket = socket_
            self._ready.set()
            try:
                for text in socket_:
                    message = json.loads(text)
                    message["received_s"] = time.time()
                    self.messages.setdefault(message["type"], []).append(message)
            except Exception:  # noqa: BLE001 (closed)
                pass

    def of_job(self, job_id: str) -> list[dict]:
        return [m for m in self.messages.get("jobs", []) if m["id"] == job_id]

    def close(self) -> None:
        self._socket.close()
        self._thread.join(5.0)


def joint_point(q) -> dict:
    return {"type": "joint", "positions_rad": [float(v) for v in q]}


def check_error(code: int, answer, status: int) -> None:
    assert code == status, (code, answer)
    assert isinstance(answer, dict) and {"code", "message", "hint"} <= set(answer), answer
    assert answer["message"] and answer["hint"], answer


def listening_addresses(port: int) -> set[str]:
    """Local addresses of the TCP sockets listening on `port` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            address, hex_port = fields[1].rsplit(":", 1)
            if int(hex_port, 16) == port and fields[3] == "0A":  # LISTEN
                found.add(address)
    return found


def test_the_gateway_drives_the_simulator_over_http(system, tmp_path):
    arm, hand = free_udp_ports(2)
    port = free_tcp_port()
    system(config(arm, hand, port))
    http = Http(port)

    # the bind: loopback only, by default
    assert listening_addresses(port) == {"0100007F"}, listening_addresses(port)
    host = http.ok("GET", "/v1/components/gateway/parameters/host")
    assert host["value"] == "127.0.0.1"

    # the spec, served without the token
    spec = http("GET", "/openapi.json", token="")[1]
    for path in (
        "/v1/move_to",
        "/v1/plan",
        "/v1/execute",
        "/v1/free_motion",
        "/v1/jobs/{job_id}",
        "/v1/stop",
        "/v1/reset",
        "/v1/scene",
        "/v1/scene/objects",
        "/v1/status",
        "/v1/position",
        "/v1/ik",
        "/v1/fk",
        "/v1/components/{component}/parameters/{name}",
        "/v1/components/{component}/lifecycle",
    ):
        assert path in spec["paths"], path
    move_to = spec["components"]["schemas"]["MoveToRequest"]["properties"]
    assert "s" in move_to["planning_time_s"]["description"] and move_to["velocity_scaling"]["maximum"] == 1.0

    # status, once the event processor has heard of every component
    deadline = time.monotonic() + 20.0
    while True:
        code, status = http("GET", "/v1/status")
        states = {c["name"]: c["lifecycle_state"] for c in status.get("components", [])} if code == 200 else {}
        if all(states.get(n) == "active" for n in ("robot", "path_planner", "command_processor", "gateway")):
            break
        assert time.monotonic() < deadline, (code, status)
        time.sleep(0.5)
    assert http.ok("GET", "/v1/components/robot/status")["plugin"] == "kuka_kr5_sdh"
    assert http.ok("GET", "/v1/components/robot/lifecycle")["state"] == "active"
    names = {p["name"] for p in http.ok("GET", "/v1/components/gateway/parameters")}
    assert {"host", "port", "token", "joint_state_rate_hz"} <= names

    # FK then IK of the pose: a solution whose FK is the pose
    tcp = http.ok("POST", "/v1/fk", {"positions_rad": VIA})
    ik = http.ok("POST", "/v1/ik", {"xyz_m": tcp["xyz_m"], "quat_xyzw": tcp["quat_xyzw"], "seed_rad": VIA})
    again = http.ok("POST", "/v1/fk", {"positions_rad": ik["solutions_rad"][0][:6]})
    assert np.allclose(again["xyz_m"], tcp["xyz_m"], atol=1e-3), (again, tcp)

    stream = Stream(port, "jobs,joint_states,events")
    try:
        # a plan (a job), then a move_to with its progress on the stream and the robot arriving
        plan = http.ok(
            "POST", "/v1/plan", {"key_points": [joint_point(BEHIND_CYLINDER)], "planning_time_s": 5.0}, status=202
        )
        planned = http.wait_job(plan["id"])
        assert planned["state"] == "succeeded", planned
        assert np.allclose(planned["result"]["path_rad"][-1], BEHIND_CYLINDER, atol=1e-6)

        moving = http.ok("POST", "/v1/move_to", {"key_points": [joint_point(VIA)], "velocity_scaling": 0.5}, status=202)
        moved = http.wait_job(moving["id"])
        assert moved["state"] == "succeeded", moved
        assert moved["result"]["final_error_rad"] < 0.01
        position = http.ok("GET", "/v1/position")
        assert np.allclose(position["positions_rad"][:6], VIA, atol=0.01), position
        time.sleep(0.3)
        progress = stream.of_job(moving["id"])
        stages = {m["feedback"]["stage"] for m in progress if "feedback" in m}
        assert "executing" in stages and progress[-1]["state"] == "succeeded", progress[-3:]
        states = stream.messages.get("joint_states", [])
        assert len(states) > 20 and len(states[-1]["positions_rad"]) >= 6

        # the result of the plan job, executed by its id: it starts at HOME, not at VIA: refused
        refused = http.wait_job(http.ok("POST", "/v1/execute", {"job": plan["id"]}, status=202)["id"])
        assert refused["state"] == "failed" and refused["error"]["hint"], refused

        # a cancel by DELETE: the robot stops short of HOME
        slow = http.ok("POST", "/v1/move_to", {"key_points": [joint_point(HOME)], "velocity_scaling": 0.1}, status=202)
        deadline = time.monotonic() + 30.0
        while not any(m.get("feedback", {}).get("stage") == "executing" for m in stream.of_job(slow["id"])):
            assert time.monotonic() < deadline, stream.of_job(slow["id"])
            time.sleep(0.05)
        time.sleep(0.5)
        cancelled = http.ok("DELETE", f"/v1/jobs/{slow['id']}")
        assert cancelled["state"] == "cancelled", cancelled
        assert cancelled["error"]["code_name"] == "CANCELLED"
        stopped = http.ok("GET", "/v1/position")["positions_rad"][:6]
        assert not np.allclose(stopped, HOME, atol=0.01)
        deadline = time.monotonic() + 5.0  # the refused execute and the cancel are events
        while not any(e["kind"] == "goal_cancelled" for e in stream.messages.get("events", [])):
            assert time.monotonic() < deadline, stream.messages.get("events")
            time.sleep(0.1)
    finally:
        stream.close()

    # bad input: each a 4xx with Sarathi's code, message and hint
    check_error(*http("POST", "/v1/ik", raw=b'{"xyz_m": [0.5, 0.0,'), 400)  # malformed JSON
    check_error(*http("POST", "/v1/ik", {"xyz_m": ["a", 0, 0.5]}), 422)  # wrong type
    check_error(*http("POST", "/v1/ik", {"xyz_m": [0.5, 0, 0.5], "extra": 1}), 422)  # unknown field
    check_error(*http("POST", "/v1/move_to", {"key_points": []}), 422)  # no key point
    check_error(
        *http(
            "POST",
            "/v1/move_to",
            {"key_points": [{"type": "joint", "positions_rad": [0.1, 0.2], "joint_names": ["a1"]}]},
        ),
        400,
    )  # names != values
    check_error(*http("POST", "/v1/ik", {"xyz_m": [0.5, 0, 0.5], "quat_xyzw": [1, 1, 0, 0]}), 400)  # not unit
    check_error(*http("POST", "/v1/ik", {"xyz_m": [5.0, 0, 0.5]}), 422)  # out of reach
    check_error(*http("GET", "/v1/no_such_endpoint"), 404)
    check_error(*http("GET", "/v1/components/no_such_component/lifecycle"), 404)
    check_error(*http("POST", "/v1/ik", raw=b"[" + b"0," * 700_000 + b"0]"), 413)  # huge body
    check_error(*http("GET", "/v1/jobs/0123456789ab"), 404)
    check_error(*http("DELETE", "/v1/jobs/0123456789ab"), 404)
    check_error(*http("GET", "/v1/status", token="wrong"), 401)
    check_error(*http("GET", "/v1/status", token=""), 401)
    check_error(*http("PUT", "/v1/components/path_planner/parameters/planning_time", {"value": "soon"}), 400)
    check_error(*http("POST", "/v1/components/gateway/lifecycle", {"transition": "deactivate"}), 409)

    # a lifecycle round trip of another component
    down = http.ok("POST", "/v1/components/trajectory_generator/lifecycle", {"transition": "deactivate"})
    assert down["state"] == "inactive" and "activate" in down["available_transitions"], down
    assert http.ok("POST", "/v1/components/trajectory_generator/lifecycle", {"transition": "activate"})["state"] == (
        "active"
    )

    # a short fuzz of the spec: no 5xx, and the system healthy afterwards
    schemathesis(http.base, tmp_path)
    assert http.ok("GET", "/v1/status")["fault_active"] is False
    assert http.ok("GET", "/v1/components/gateway/status")["lifecycle_state"] == "active"

    # a client in another language
    node = shutil.which("node")
    if node:
        run = subprocess.run(
            [node, str(ROOT / "examples" / "gateway_client.mjs")],
            capture_output=True,
            text=True,
            timeout=120,
            env={"SARATHI_GATEWAY": http.base, "SARATHI_TOKEN": TOKEN, "PATH": ""},
        )
        assert run.returncode == 0, run.stdout + run.stderr
        assert "arrived" in run.stdout, run.stdout
    assert http.ok("GET", "/v1/status")["fault_active"] is False


#: what the fuzz leaves out: what moves the robot or changes the system (the lifecycle, parameters, the scene)
FUZZ_EXCLUDED = (
    "/v1/move_to",
    "/v1/execute",
    "/v1/free_motion",
    "/v1/stop",
    "/v1/reset",
    "/v1/components/{component}/lifecycle",
    "/v1/components/{component}/parameters/{name}",
    "/v1/scene",
    "/v1/scene/objects",
    "/v1/scene/objects/{object_id}",
)


def schemathesis(base: str, workdir) -> None:
    command = [
        sys.executable,
        "-m",
        "schemathesis.cli",
        "run",
        f"{base}/openapi.json",
        "--checks",
        "not_a_server_error",
        "--max-examples",
        "15",
        "-H",
        f"Authorization: Bearer {TOKEN}",
        "--request-timeout",
        "20",
        "--seed",
        "7",
        "--no-color",
    ]
    for path in FUZZ_EXCLUDED:
        command += ["--exclude-path", path]
    run = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=workdir)  # its .schemathesis/
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
