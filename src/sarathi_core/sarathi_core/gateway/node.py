"""Gateway node: Sarathi over HTTP/JSON and a WebSocket (``gateway``, no plugin group).

On configure it connects to the running system as a client (`sarathi_core.client.Sarathi`, and a
`GraphClient` for the lifecycle and parameter listings) and builds the FastAPI app
(`sarathi_core.gateway.app`); on activate it serves it with uvicorn in a thread of its own on
``host:port`` (127.0.0.1 by default; off loopback only with a `token`); on deactivate it stops
serving. It follows ``/sarathi/joint_states_slow`` (50 Hz; ``/joint_states`` once
`joint_state_rate_hz` asks for more), ``/sarathi/report`` and ``/sarathi/events`` and passes them
to the WebSocket clients that want them, with the progress of the jobs.
"""

from __future__ import annotations

import dataclasses
import ipaddress
import math
import threading
import time
from typing import Any

from sensor_msgs.msg import JointState

from sarathi_core.component import EVENTS_QOS, EVENTS_TOPIC, SLOW_JOINT_STATES_TOPIC, SLOW_RATE_HZ, Component, Thinned
from sarathi_core.framework.errors import ConfigError, ErrorCode, NotReadyError, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.gateway.errors import GatewayError
from sarathi_msgs.msg import Event, Report

REPORT_TOPIC = "/sarathi/report"
_SEVERITY = {
    Event.DEBUG: "debug",
    Event.INFO: "info",
    Event.WARN: "warn",
    Event.ERROR: "error",
    Event.CRITICAL: "critical",
}
_STAGE = {
    Report.STAGE_IDLE: "idle",
    Report.STAGE_PLANNING: "planning",
    Report.STAGE_TIMING: "timing",
    Report.STAGE_EXECUTING: "executing",
}


def is_loopback(host: str) -> bool:
    """Whether `host` (an address or 'localhost') is on loopback only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _finite(values: Any) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in values]


def _stamp_s(header: Any) -> float:
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def _error(msg: Any) -> dict[str, Any]:
    try:
        name = ErrorCode(msg.val).name
    except ValueError:
        name = "UNKNOWN"
    return {"code": int(msg.val), "code_name": name, "message": msg.message, "hint": msg.hint}


class Admin:
    """Lifecycle and parameter listings of the components, through their standard services."""

    def __init__(self, graph: Any) -> None:
        self.graph = graph

    def resolve(self, component: str) -> str:
        """``robot`` or ``/sarathi/robot`` -> ``/sarathi/robot``; an unknown component is a 404 at once (the
        graph's view, not a wait for its services)."""
        from sarathi_core.ros.graph import NAMESPACE, GraphError

        short = component.rsplit("/", 1)[-1]
        running = {
            name for name, namespace in self.graph.node.get_node_names_and_namespaces() if namespace == NAMESPACE
        }
        if short not in running or component not in (short, f"{NAMESPACE}/{short}"):
            components = sorted(n for n in running if not n.startswith(("sarathi_", "_")) and "/" not in n)
            raise GatewayError(
                f"no component '{component}' is running",
                f"running components: {', '.join(components) or 'none'}",
                http_status=404,
            )
        try:
            return self.graph.resolve(short)
        except GraphError as exc:
            raise GatewayError(exc.message, exc.hint, http_status=404) from None

    def parameters(self, component: str) -> list[dict[str, Any]]:
        from sarathi_core.cli.params import TYPE_NAMES, _range_hint, value_of

        node = self.resolve(component)
        names = [n for n in self.graph.list_parameters(node) if n != "use_sim_time"]
        descriptors = self.graph.describe_parameters(node, names)
        values = self.graph.get_parameters(node, names)
        return [
            {
                "name": name,
                "type": TYPE_NAMES.get(d.type, "?"),
                "value": value_of(v),
                "description": d.description,
                "range": _range_hint(d).removeprefix("allowed: "),
                "read_only": d.read_only,
            }
            for name, d, v in zip(names, descriptors, values)
        ]

    def lifecycle(self, component: str) -> tuple[str, list[str]]:
        node = self.resolve(component)
        return self.graph.lifecycle_state(node), self.graph.available_transitions(node)

    def change_state(self, component: str, transition: str) -> bool:
        return self.graph.change_state(self.resolve(component), transition)


class Gateway(Component):
    COMPONENT = "gateway"
    PARAMETERS = (
        ParameterSpec(
            "host",
            "127.0.0.1",
            "Address the HTTP server binds to; off loopback (e.g. 0.0.0.0) only with a token.",
            read_only=True,
        ),
        ParameterSpec(
            "port",
            8470,
            "TCP port of the HTTP server; 0 = any free port (its URL is in the status).",
            min_value=0,
            max_value=65535,
            read_only=True,
        ),
        ParameterSpec(
            "token",
            "",
            "Bearer token every request must carry ('Authorization: Bearer <token>'; "
            "'?token=' on the WebSocket); empty = none. Required when host is not loopback.",
            persist=False,
        ),
        ParameterSpec(
            "joint_state_rate_hz",
            50.0,
            "Rate of joint states on the WebSocket stream, Hz (up to 50 "
            "from /sarathi/joint_states_slow; more follows the 250 Hz /joint_states).",
            min_value=1.0,
            max_value=250.0,
        ),
        ParameterSpec(
            "max_body_bytes",
            1048576,
            "Largest request body, bytes; a larger one is refused with 413.",
            min_value=1024,
            max_value=1 << 30,
            read_only=True,
        ),
        ParameterSpec(
            "request_timeout_s",
            10.0,
            "Longest wait for a component's answer (a query, a goal's "
            "acceptance), s; a motion itself runs as long as it takes.",
            min_value=0.5,
            max_value=300.0,
            read_only=True,
        ),
        ParameterSpec(
            "keep_jobs",
            100,
            "Ended jobs kept for GET /v1/jobs/{id} (the oldest go first).",
            min_value=1,
            max_value=10000,
        ),
    )

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        from sarathi_core.gateway.jobs import JobRegistry
        from sarathi_core.gateway.stream import StreamHub

        self.hub = StreamHub()
        self.jobs = JobRegistry(self.param("keep_jobs"), self._job_changed)
        self._sarathi: Any = None
        self._graph: Any = None
        self._app: Any = None
        self._server: Any = None
        self._thread: threading.Thread | None = None
        self._full_rate = False
        self._thinned = Thinned(self.param("joint_state_rate_hz"))
        self.fast_subscription(JointState, SLOW_JOINT_STATES_TOPIC, lambda msg: self._on_joint_state(msg, False), 10)
        self.create_subscription(Report, REPORT_TOPIC, self._on_report, 10)
        self.create_subscription(Event, EVENTS_TOPIC, self._on_event, EVENTS_QOS)
        self._follow_rate()

    # -------------------------------------------------------------- lifecycle
    def on_configure_component(self) -> None:
        from sarathi_core.client import Sarathi
        from sarathi_core.gateway.app import AppOptions, Backend, build_app
        from sarathi_core.ros.graph import GraphClient

        host, token = self.param("host"), self.param("token")
        if not is_loopback(host):
            if not token:
                raise ConfigError(
                    f"the gateway would serve on {host}, off loopback, without a token",
                    hint="set the gateway's `token` parameter (or keep host 127.0.0.1)",
                )
            self.get_logger().warning(f"serving off loopback on {host}: every request needs the token")
        timeout_s = self.param("request_timeout_s")
        # node names beginning sarathi_client_ are tools, not components (sarathi_core.ros.graph)
        self._sarathi = Sarathi(timeout_s=timeout_s, name="sarathi_client_gateway")
        self._graph = GraphClient("sarathi_client_gateway_admin")
        backend = Backend(
            self._sarathi, Admin(self._graph), self.jobs, self.hub, self.COMPONENT, cancel_timeout_s=timeout_s
        )
        self._app = build_app(backend, AppOptions(token=token, max_body_bytes=self.param("max_body_bytes")))

    def on_activate_component(self) -> None:
        import uvicorn

        host, port = self.param("host"), self.param("port")
        config = uvicorn.Config(
            self._app,
            host=host,
            port=port,
            log_level="warning",
            access_log=False,
            lifespan="off",
            ws="websockets-sansio",
            timeout_graceful_shutdown=2,
            ws_ping_interval=None,
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._server.run, name="gateway-http", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 10.0
        while not self._server.started and self._thread.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not self._server.started:
            self._stop_server()
            raise NotReadyError(
                f"the gateway could not serve on {host}:{port}",
                hint="is the port taken? give the gateway another `port` (0 = any free one)",
            )
        bound = self._server.servers[0].sockets[0].getsockname()[1]
        url = f"http://{host}:{bound}"
        self.state.values.update(url=url, spec=f"{url}/openapi.json")
        self.get_logger().info(f"serving on {url} (spec: {url}/openapi.json, docs: {url}/docs)")

    def on_deactivate_component(self) -> None:
        self._stop_server()

    def on_cleanup_component(self) -> None:
        self._stop_server()
        self._app = None
        for client in (self._sarathi, self._graph):
            if client is not None:
                client.close()
        self._sarathi = self._graph = None

    def _stop_server(self) -> None:
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(5.0)
        self._server = self._thread = None
        self.state.values.pop("url", None)
        self.state.values.pop("spec", None)

    def check_parameter(self, name: str, value: Any) -> str | None:
        if name == "token" and not value and not is_loopback(self.param("host")):
            return f"the gateway serves on {self.param('host')}, off loopback: it needs a token"
        return None

    def on_parameters_changed(self, changed: dict[str, Any]) -> None:
        if "token" in changed and self._app is not None:
            self._app.options = dataclasses.replace(self._app.options, token=changed["token"])
        if "keep_jobs" in changed:
            self.jobs.keep = changed["keep_jobs"]
        if "joint_state_rate_hz" in changed:
            self._follow_rate()

    def _follow_rate(self) -> None:
        rate_hz = self.param("joint_state_rate_hz")
        self._thinned = Thinned(rate_hz)
        if rate_hz > SLOW_RATE_HZ and not self._full_rate:  # once asked, the full stream stays followed
            self._full_rate = True
            self.fast_subscription(JointState, "/joint_states", lambda msg: self._on_joint_state(msg, True), 10)

    # ----------------------------------------------------------------- stream
    def _on_joint_state(self, msg: JointState, full_rate: bool) -> None:
        if not self.is_active or not self.hub.wants("joint_states"):
            return
        rate_hz = self.param("joint_state_rate_hz")
        if full_rate != (rate_hz > SLOW_RATE_HZ):
            return
        if rate_hz != SLOW_RATE_HZ and not self._thinned.due():  # the slow stream at 50 Hz: passed as it comes
            return
        self.hub.post(
            "joint_states",
            {
                "stamp_s": _stamp_s(msg.header),
                "sent_s": time.time(),
                "joint_names": list(msg.name),
                "positions_rad": _finite(msg.position),
                "velocities_rad_s": _finite(msg.velocity),
            },
        )

    def _on_report(self, msg: Report) -> None:
        if not self.is_active or not self.hub.wants("reports"):
            return
        p, q = msg.tcp_pose.pose.position, msg.tcp_pose.pose.orientation
        self.hub.post(
            "reports",
            {
                "stamp_s": _stamp_s(msg.header),
                "active_goal_id": msg.active_goal_id,
                "stage": _STAGE.get(msg.stage, str(msg.stage)),
                "progress": msg.progress if math.isfinite(msg.progress) else None,
                "fault_active": msg.fault_active,
                "fault": _error(msg.fault),
                "joint_names": list(msg.robot_state.name),
                "positions_rad": _finite(msg.robot_state.position),
                "tcp_xyz_m": _finite([p.x, p.y, p.z]),
                "tcp_quat_xyzw": _finite([q.x, q.y, q.z, q.w]),
                "components": {c.name: c.lifecycle_state.label for c in msg.components},
            },
        )

    def _on_event(self, msg: Event) -> None:
        if not self.is_active or not self.hub.wants("events"):
            return
        self.hub.post(
            "events",
            {
                "stamp_s": _stamp_s(msg.header),
                "source": msg.source,
                "severity": _SEVERITY.get(msg.severity, str(msg.severity)),
                "kind": msg.type,
                "error": _error(msg.error),
                "data": {kv.key: kv.value for kv in msg.data},
            },
        )

    def _job_changed(self, job: Any) -> None:
        if not self.hub.wants("jobs"):
            return
        message: dict[str, Any] = {"id": job.id, "kind": job.kind, "state": job.state}
        if job.feedback is not None:
            f = job.feedback
            message["feedback"] = {
                "stage": f.stage,
                "progress": f.progress,
                "tracking_error_rad": f.tracking_error,
                "positions_rad": _finite(f.positions),
                "detail": f.detail,
            }
        if isinstance(job.error, SarathiError):
            message["error"] = {
                "code": int(job.error.code),
                "code_name": job.error.code.name,
                "message": job.error.message,
                "hint": job.error.hint,
            }
        self.hub.post("jobs", message)


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([Gateway], args)
