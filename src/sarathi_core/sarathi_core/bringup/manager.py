"""The lifecycle manager: starts a system from its config and brings it up in order.

Each component runs in its own process by default (``compose: true`` puts them
all in one). Components are configured and activated in parallel, each after those
it depends on (``after:``); one that fails is reported with its reason and hint while the rest keep running.
`Bringup.stop` ends every process it started (SIGINT, then SIGKILL after a
grace period), and children die with the manager even if it is killed.

A config with a ``host:`` section is one host of a system split across hosts
(`sarathi_core.bringup.hosts`): before anything starts, the manager sets up DDS for
the network between the hosts and meets every peer's manager (refusing a peer that does
not answer, one on another domain id, a component named on two hosts); a component that
comes ``after`` one on a peer waits until the peer reports it active; a peer that falls
silent is reported as a CRITICAL ``component_crashed`` event per component of it (so the
event processor on the cell latches a fault and stops the arm, and the command processor on
the server aborts the goal that waited on the cell).
"""

from __future__ import annotations

import ctypes
import dataclasses
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import yaml

from sarathi_core.bringup import hosts
from sarathi_core.bringup.config import SystemConfig
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.recovery import reset_hint
from sarathi_core.framework.settings import state_dir
from sarathi_core.ros.graph import NAMESPACE, GraphClient, GraphError

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


@dataclasses.dataclass
class Outcome:
    """How one component came up."""

    name: str
    state: str = "not started"
    plugin: str = ""
    ok: bool = False
    message: str = ""
    hint: str = ""
    seconds: float = 0.0


@dataclasses.dataclass
class Child:
    name: str  # process name: a component, "composed" or a helper
    components: tuple[str, ...]
    process: subprocess.Popen
    log_path: pathlib.Path
    command: tuple[str, ...] = ()
    env: dict[str, str] = dataclasses.field(default_factory=dict)
    restarts: int = 0

    def tail(self, lines: int = 8) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""


class Bringup:
    """Start, bring up, watch and stop one system."""

    def __init__(self, config: SystemConfig, log_dir: pathlib.Path | None = None, verbose: bool = False) -> None:
        self.config = config
        stamp = time.strftime("%Y%m%d-%H%M%S")
        self.log_dir = log_dir or state_dir() / "logs" / f"{stamp}-{config.name}-{os.getpid()}"
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.verbose = verbose
        self.children: list[Child] = []
        self.outcomes: dict[str, Outcome] = {c.name: Outcome(c.name) for c in config.components}
        self.graph: GraphClient | None = None
        self._events_pub = None
        self._events_lock = threading.Lock()
        self.hello: hosts.HelloService | None = None
        self.peer_answers: dict[str, dict] = {}  # host -> its answer when we met
        self.startup_s = 0.0

    # ------------------------------------------------------------------ start
    def _params_file(self, names: tuple[str, ...], tag: str) -> pathlib.Path:
        data = {}
        for name in names:
            component = self.config.component(name)
            parameters = dict(component.parameters)
            if component.plugin is not None:
                parameters["plugin"] = component.plugin
            data[f"{NAMESPACE}/{name}"] = {"ros__parameters": parameters}
        path = self.log_dir / f"{tag}.params.yaml"
        path.write_text(yaml.safe_dump(data) if data else "{}\n")
        return path

    def _spawn(
        self, name: str, command: list[str], components: tuple[str, ...], env: dict[str, str] | None = None
    ) -> Child:
        log_path = self.log_dir / f"{name}.log"
        child = Child(
            name, components, self._popen(command, log_path, env, "wb"), log_path, tuple(command), dict(env or {})
        )
        self.children.append(child)
        return child

    def _popen(self, command, log_path: pathlib.Path, env: dict[str, str] | None, mode: str) -> subprocess.Popen:
        log = open(log_path, mode)
        process = subprocess.Popen(
            list(command),
            stdin=subprocess.DEVNULL,
            stdout=None if self.verbose else log,
            stderr=subprocess.STDOUT if not self.verbose else None,
            env={**os.environ, **(env or {})},
            preexec_fn=_die_with_parent,
            process_group=0,
        )  # a terminal's Ctrl-C reaches only the manager, which stops them in order
        log.close()
        return process

    def start(self) -> dict[str, Outcome]:
        """Start every process and bring every component up; returns each one's outcome."""
        began = time.monotonic()
        if self.config.host is not None:
            self._meet_peers()
        self.graph = GraphClient("sarathi_lifecycle_manager")
        running = [
            node for node in sorted(set(self.graph.sarathi_nodes(settle_s=1.0))) if self._answers(node)
        ]  # discovery may still list nodes that are gone
        if self.config.host is not None:  # the peers' components run too: only ours must not
            ours = {f"{NAMESPACE}/{c.name}" for c in self.config.components}
            running = [node for node in running if node in ours]
        if running:
            self.graph.close()
            self.graph = None
            domain = os.environ.get("ROS_DOMAIN_ID", "0")
            raise SarathiError(
                f"a Sarathi system is already running on ROS_DOMAIN_ID={domain} "
                f"({', '.join(n.rsplit('/', 1)[-1] for n in running)})",
                hint="stop it first (Ctrl-C where './sarathi up' runs), or start this one with another ROS_DOMAIN_ID",
                code=ErrorCode.BUSY,
            )
        for helper in self.config.processes:
            command = list(helper.command)
            if command[0] in ("python", "python3"):  # the environment's interpreter
                command[0] = sys.executable
            self._spawn(helper.name, command, (), dict(helper.env))
            if helper.ready_after_s:
                time.sleep(helper.ready_after_s)
        names = tuple(c.name for c in self.config.components)
        runner = [sys.executable, "-m", "sarathi_core.bringup.runner"]
        if self.config.compose:
            params = self._params_file(names, "composed")
            self._spawn("composed", runner + list(names) + ["--ros-args", "--params-file", str(params)], names)
        else:
            for name in names:
                params = self._params_file((name,), name)
                self._spawn(name, runner + [name, "--ros-args", "--params-file", str(params)], (name,))
        for component in self.config.components:  # clients now: they are matched while the processes start
            node = f"{NAMESPACE}/{component.name}"
            self.graph.wait_service(f"{node}/change_state", _change_state_type(), timeout_s=0.0)
            self.graph.wait_service(f"{node}/get_status", _get_status_type(), timeout_s=0.0)
        self._bring_up_all(began)
        if self.hello is not None:  # from now on a silent peer is a fault (not while both come up)
            self.hello.watch()
        self.startup_s = time.monotonic() - began
        return self.outcomes

    # ------------------------------------------------------------------ hosts
    def _meet_peers(self) -> None:
        """Set up this host's DDS environment and meet every peer's manager (see `hosts`)."""
        host = self.config.host
        os.environ.update(hosts.host_environment(host, state_dir() / "hosts"))
        self.hello = hosts.HelloService(host, self._describe, self._peer_lost, self._peer_back)
        self.hello.start()
        try:
            self.peer_answers = self.hello.meet_peers()
        except SarathiError:
            self.hello.close()
            self.hello = None
            raise

    def _describe(self) -> dict:
        host = self.config.host
        return {
            "domain_id": host.effective_domain_id() if host else 0,
            "config": self.config.source,
            "components": {name: outcome.state for name, outcome in self.outcomes.items()},
        }

    def _peer_lost(self, peer: hosts.Peer, answer: dict) -> None:
        names = sorted(answer.get("components", {}))
        print(
            f"lost host {peer.name} ({peer.address}): no answer for {self.config.host.peer_lease_s:.2f} s; "
            f"its components are out of reach: {', '.join(names) or 'none known'}",
            file=sys.stderr,
            flush=True,
        )
        for name in names:
            self.report_event(
                "component_crashed",
                name,
                ErrorCode.COMMUNICATION_LOST,
                f"{name} on host {peer.name} ({peer.address}) is out of reach: the link to {peer.name} is lost",
                f"restore the network to {peer.name} (ping {peer.address}); once './sarathi status' shows its "
                "components again, './sarathi reset' (service /sarathi/reset)",
                data={"host": peer.name},
            )

    def _peer_back(self, peer: hosts.Peer, answer: dict) -> None:
        names = sorted(answer.get("components", {}))
        print(f"host {peer.name} ({peer.address}) answers again: {', '.join(names)}", file=sys.stderr, flush=True)
        from sarathi_msgs.msg import Event

        self.report_event(
            "host_recovered",
            "",
            ErrorCode.SUCCESS,
            f"host {peer.name} ({peer.address}) answers again",
            "clear the fault with './sarathi reset' once every component is active",
            severity=Event.INFO,
            data={"host": peer.name},
        )

    def _remote_ready(self, name: str, deadline: float) -> None:
        """Wait until the peer that runs component `name` reports it active (or `deadline`)."""
        peer = next(
            (self.hello.peers[h].peer for h, a in self.peer_answers.items() if name in a.get("components", {})), None
        )
        while peer is not None and time.monotonic() < deadline:
            answer = hosts.ask(peer.address, peer.hello_port, self.hello.answer(), timeout_s=1.0)
            if answer is not None and answer.get("components", {}).get(name) == "active":
                return
            time.sleep(0.5)

    def _bring_up_all(self, began: float) -> None:
        """Configure and activate every component, each as soon as those it comes `after` are done (up
        or failed): independent components in parallel, since each waits mostly for its own process
        to start (one after the other, the transitions alone took ~0.3 s per component under load)."""
        done = {c.name: threading.Event() for c in self.config.components}

        remote = {name for answer in self.peer_answers.values() for name in answer.get("components", {})}

        def bring(component) -> None:
            try:
                for dependency in component.after:
                    if dependency in done:
                        done[dependency].wait()
                    elif dependency in remote:  # on a peer host
                        self._remote_ready(dependency, began + self.config.startup_timeout_s)
                self._bring_up(component.name, began)
            finally:
                done[component.name].set()

        threads = [
            threading.Thread(target=bring, args=(c,), name=f"bringup-{c.name}", daemon=True)
            for c in self.config.components
        ]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()

    def _answers(self, node: str) -> bool:
        try:
            self.graph.status(node, timeout_s=1.0)
        except GraphError:
            return False
        return True

    def _child_of(self, name: str) -> Child | None:
        return next((c for c in self.children if name in c.components), None)

    def _bring_up(self, name: str, began: float) -> None:
        outcome = self.outcomes[name]
        node = f"{NAMESPACE}/{name}"
        child = self._child_of(name)
        deadline = time.monotonic() + self.config.startup_timeout_s
        while not self.graph.wait_service(f"{node}/change_state", _change_state_type(), timeout_s=0.2):
            if child is not None and child.process.poll() is not None:
                outcome.state = "exited"
                outcome.message = f"its process exited with code {child.process.returncode}"
                outcome.hint = f"see {child.log_path}; last lines:\n{child.tail()}"
                return
            if time.monotonic() > deadline:
                outcome.state = "not responding"
                outcome.message = f"no lifecycle services after {self.config.startup_timeout_s:.0f} s"
                outcome.hint = f"see {child.log_path if child else self.log_dir}"
                return
        try:
            self.graph.lifecycle_state(node)  # also after a restart: the server is new (see change_state)
            for transition in ("configure", "activate"):
                if not self.graph.change_state(node, transition):
                    self._record_failure(outcome, node, transition)
                    return
            status = self.graph.status(node)
            outcome.state, outcome.plugin, outcome.ok = "active", status.plugin, True
        except GraphError as exc:
            outcome.state, outcome.message, outcome.hint = "unknown", exc.message, exc.hint
        outcome.seconds = time.monotonic() - began

    def _record_failure(self, outcome: Outcome, node: str, transition: str) -> None:
        try:
            status = self.graph.status(node)
            outcome.state, outcome.plugin = status.lifecycle_state.label, status.plugin
            outcome.message = f"{transition} failed: {status.last_error.message or 'no reason given'}"
            outcome.hint = status.last_error.hint
        except GraphError as exc:
            outcome.state, outcome.message, outcome.hint = "unknown", f"{transition} failed", exc.message

    # ------------------------------------------------------------------ watch
    def dead_children(self) -> list[Child]:
        return [c for c in self.children if c.process.poll() is not None]

    def report_crash(self, child: Child) -> None:
        """A CRITICAL component_crashed event per component of `child` (its process has exited): the event
        processor latches a fault and stops motion, the command processor aborts the goal it waited on."""
        for name in child.components:
            self.report_event(
                "component_crashed",
                name,
                ErrorCode.COMPONENT_CRASHED,
                f"{name}'s process exited with code {child.process.returncode}",
                reset_hint(
                    name,
                    f"see {child.log_path}; the lifecycle manager "
                    "restarts it; once it is active again ('./sarathi status')",
                ),
            )

    def report_event(
        self,
        kind: str,
        component: str,
        code: int,
        message: str,
        hint: str,
        severity: int | None = None,
        data: dict[str, str] | None = None,
    ) -> None:
        """Publish an event of the lifecycle manager on /sarathi/events (CRITICAL unless `severity`)."""
        graph = self.graph
        if graph is None:
            return
        from diagnostic_msgs.msg import KeyValue

        from sarathi_core.component import EVENTS_QOS, EVENTS_TOPIC
        from sarathi_core.ros.messages import error_msg
        from sarathi_msgs.msg import Event

        with self._events_lock:  # from the main thread and the hello watch
            if self._events_pub is None:
                self._events_pub = graph.node.create_publisher(Event, EVENTS_TOPIC, EVENTS_QOS)
            pairs = dict(data or {})
            if component:
                pairs.update(component=component, node=f"{NAMESPACE}/{component}")
            event = Event(
                source=f"{NAMESPACE}/lifecycle_manager",
                severity=Event.CRITICAL if severity is None else severity,
                type=kind,
                error=error_msg(code, message, hint),
                data=[KeyValue(key=k, value=v) for k, v in pairs.items()],
            )
            event.header.stamp = graph.node.get_clock().now().to_msg()
            self._events_pub.publish(event)

    def restart(self, child: Child) -> list[Outcome]:
        """Start a component process that died again (its log goes on) and bring its components up.

        The event processor has reported it meanwhile (component_crashed) and the goal it
        served was aborted; its remembered settings apply again on the new start."""
        self.report_crash(child)
        child.restarts += 1
        with open(child.log_path, "ab") as log:
            log.write(f"\n--- restarted by the lifecycle manager (restart {child.restarts}) ---\n".encode())
        child.process = self._popen(child.command, child.log_path, child.env, "ab")
        began = time.monotonic()
        for name in child.components:
            self.outcomes[name] = Outcome(name)
            self._bring_up(name, began)
        return [self.outcomes[name] for name in child.components]

    # ------------------------------------------------------------------- stop
    def stop(self, grace_s: float = 5.0) -> None:
        """End every started process: SIGINT in reverse start order, SIGKILL after `grace_s`."""
        if self.hello is not None:
            self.hello.close()
            self.hello = None
        if self.graph is not None:
            self.graph.close()
            self.graph = None
        for child in reversed(self.children):
            if child.process.poll() is None:
                child.process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + grace_s
        for child in reversed(self.children):
            try:
                child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                child.process.kill()
                child.process.wait()

    def __enter__(self) -> Bringup:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _change_state_type() -> type:
    from lifecycle_msgs.srv import ChangeState

    return ChangeState


def _get_status_type() -> type:
    from sarathi_msgs.srv import GetStatus

    return GetStatus
