"""A small client of a running Sarathi graph, for the CLI and the lifecycle manager.

It talks only through the standard interfaces every node has (lifecycle and
parameter services) and Sarathi's ``~/get_status``, so it works on machines
without ros2cli. It owns its rclpy context and spins it in a background thread.
"""

from __future__ import annotations

import difflib
import os
import threading
import time
from typing import Any

import rclpy
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_msgs.msg import ComponentStatus
from sarathi_msgs.srv import GetStatus

NAMESPACE = "/sarathi"
#: Nodes of Sarathi's own tools (CLI, lifecycle manager, client library), not components.
_TOOL_NODES = ("sarathi_cli_", "sarathi_lifecycle_manager_", "sarathi_client_")


def is_component_node(name: str, namespace: str) -> bool:
    """Whether the node `namespace`/`name` is one of the framework's components (or a side node of
    one), not a tool of Sarathi's (CLI, lifecycle manager, client library) nor anyone else's."""
    return namespace == NAMESPACE and not name.startswith(_TOOL_NODES)


TRANSITIONS = {
    "configure": Transition.TRANSITION_CONFIGURE,
    "activate": Transition.TRANSITION_ACTIVATE,
    "deactivate": Transition.TRANSITION_DEACTIVATE,
    "cleanup": Transition.TRANSITION_CLEANUP,
    "shutdown": Transition.TRANSITION_UNCONFIGURED_SHUTDOWN,
}


class GraphError(SarathiError):
    """A node or service of the graph that cannot be reached or refused a call."""


def _wait_for_service(client: Any, timeout_s: float) -> bool:
    """Whether `client`'s server is there within `timeout_s`, looked at every 10 ms (rclpy's
    wait_for_service sleeps in steps of 0.25 s: a bring-up asks a few new services per component)."""
    deadline = time.monotonic() + timeout_s
    while not client.service_is_ready():
        if time.monotonic() >= deadline or not client.context.ok():
            return False
        time.sleep(0.01)
    return True


class GraphClient:
    """Calls services of the running graph with timeouts. Use as a context manager."""

    def __init__(self, name: str = "sarathi_cli") -> None:
        self._context = rclpy.Context()
        rclpy.init(context=self._context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(
            f"{name}_{os.getpid()}", namespace=NAMESPACE, context=self._context, start_parameter_services=False
        )
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        self._clients: dict[tuple[type, str], Any] = {}
        self._clients_lock = threading.Lock()
        self._settled: set[str] = set()  # services whose server matched our client

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # the context was shut down under us: we are closing
            pass

    def close(self) -> None:
        for client in self._clients.values():
            self.node.destroy_client(client)
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=2.0)

    def __enter__(self) -> GraphClient:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # ---------------------------------------------------------------- discovery
    def sarathi_nodes(self, settle_s: float = 1.0) -> list[str]:
        """Fully qualified names of the Sarathi components discovered within `settle_s`."""
        deadline = time.monotonic() + settle_s
        last: list[str] = []
        stable_since = time.monotonic()
        while True:
            found = sorted(
                f"{namespace}/{name}"
                for name, namespace in self.node.get_node_names_and_namespaces()
                if namespace == NAMESPACE and not name.startswith(_TOOL_NODES)
            )
            if found != last:
                last, stable_since = found, time.monotonic()
            if time.monotonic() >= deadline and time.monotonic() - stable_since > 0.3:
                return last
            time.sleep(0.05)

    def resolve(self, name: str, known: list[str] | None = None) -> str:
        """``robot`` or ``/sarathi/robot`` -> ``/sarathi/robot``, if that component is up."""
        fqn = name if name.startswith("/") else f"{NAMESPACE}/{name}"
        if self.wait_service(f"{fqn}/get_status", GetStatus, timeout_s=5.0):
            return fqn
        known = known if known is not None else self.sarathi_nodes()
        short = [n.rsplit("/", 1)[-1] for n in known]
        guess = difflib.get_close_matches(name.rsplit("/", 1)[-1], short, n=1)
        hint = f"did you mean '{guess[0]}'? " if guess else ""
        hint += (
            f"running components: {', '.join(short)}"
            if short
            else "no component is running: start a system with './sarathi up'"
        )
        raise GraphError(f"no component '{name}' is running", code=ErrorCode.INVALID_REQUEST, hint=hint)

    # ---------------------------------------------------------------- services
    def _client(self, srv_type: type, name: str) -> Any:
        key = (srv_type, name)
        with self._clients_lock:
            if key not in self._clients:
                self._clients[key] = self.node.create_client(srv_type, name)
            return self._clients[key]

    def wait_service(self, name: str, srv_type: type, timeout_s: float) -> bool:
        return _wait_for_service(self._client(srv_type, name), timeout_s)

    def call(self, srv_type: type, name: str, request: Any, timeout_s: float = 5.0, attempts: int = 1) -> Any:
        """Call service `name`; raises GraphError if it is absent or does not answer in time.

        attempts > 1 asks again after a timeout (only for calls without side effects: a fresh
        client's first answer can be lost while DDS still matches the server's reply writer).
        """
        return self._ask(self._client(srv_type, name), name, request, timeout_s, attempts)

    def matched(self, node: str, timeout_s: float) -> bool:
        """Whether `node`'s process answers get_status on a client made now, within `timeout_s`.

        A server drops its answer to a client whose reply reader it has not matched yet (rmw_fastrtps:
        "client will not receive response"); on a loaded machine that matching can lag by seconds.
        Clients made before this one are matched too once it is answered (the server learns of them
        first), so a call that must not be repeated is safe after it.
        """
        name = f"{node}/get_status"
        client = self.node.create_client(GetStatus, name)
        try:
            self._ask(client, name, GetStatus.Request(), timeout_s, attempts=max(1, round(timeout_s)))
            return True
        except GraphError:
            return False
        finally:
            self.node.destroy_client(client)

    def settle(self, node: str, srv_type: type, name: str, timeout_s: float = 10.0) -> None:
        """Before the first call of service `name` (served by `node`) that must not be repeated: its
        client made, then `matched` — once per client, as a client made later needs its own match."""
        self._client(srv_type, name)
        if name not in self._settled and self.matched(node, timeout_s):
            self._settled.add(name)

    def _ask(self, client: Any, name: str, request: Any, timeout_s: float, attempts: int) -> Any:
        if not _wait_for_service(client, min(timeout_s, 3.0)):
            raise GraphError(
                f"service {name} is not available",
                code=ErrorCode.NOT_READY,
                hint="is the system up? check with './sarathi status'",
            )
        for _attempt in range(attempts):
            done = threading.Event()
            future = client.call_async(request)
            future.add_done_callback(lambda _f, done=done: done.set())
            if done.wait(timeout_s / attempts):
                break
            future.cancel()
        else:
            raise GraphError(
                f"service {name} did not answer within {timeout_s:.1f} s",
                code=ErrorCode.TIMEOUT,
                hint="the component may be stuck; see its log",
            )
        if future.exception() is not None:
            raise GraphError(f"service {name} failed: {future.exception()}")
        return future.result()

    # --------------------------------------------------------------- lifecycle
    def status(self, node: str, max_events: int = 0, timeout_s: float = 3.0) -> ComponentStatus:
        response = self.call(
            GetStatus, f"{node}/get_status", GetStatus.Request(max_events=max_events), timeout_s, attempts=2
        )
        return response.components[0]

    def lifecycle_state(self, node: str, timeout_s: float = 10.0) -> str:
        return self.call(GetState, f"{node}/get_state", GetState.Request(), timeout_s, attempts=3).current_state.label

    def available_transitions(self, node: str, timeout_s: float = 10.0) -> list[str]:
        response = self.call(
            GetAvailableTransitions,
            f"{node}/get_available_transitions",
            GetAvailableTransitions.Request(),
            timeout_s,
            attempts=3,
        )
        return [t.transition.label for t in response.available_transitions]

    def change_state(self, node: str, transition: str, timeout_s: float = 30.0) -> bool:
        """Run one lifecycle transition by label; refuses one that is not possible now.

        The label is tried at once (a bring-up makes two transitions per component, and each
        extra query costs a service discovery on a loaded machine); only if the node refuses it
        are its possible transitions asked: a variant of it (shutdown's) is run, else the error
        says what is possible."""
        name = f"{node}/change_state"
        if name not in self._settled:
            # as `settle`, with a question the node answers in any state: its client made first, then a
            # question that may be asked again (a transition must not be asked twice)
            self._client(ChangeState, name)
            self.lifecycle_state(node)
            self._settled.add(name)
        request = ChangeState.Request()
        request.transition.label = transition
        if self.call(ChangeState, name, request, timeout_s).success:
            return True
        labels = self.available_transitions(node)
        if transition in labels:
            return False  # possible, and it ran: the component's own step failed
        wanted = next((label for label in labels if label.startswith(transition)), None)  # shutdown variants
        if wanted is None:
            state = self.lifecycle_state(node)
            possible = ", ".join(sorted({label.split("_")[0] for label in labels})) or "none"
            raise GraphError(
                f"{node} is {state}: '{transition}' is not possible from there",
                code=ErrorCode.INVALID_REQUEST,
                hint=f"possible now: {possible}",
            )
        request.transition.label = wanted
        return self.call(ChangeState, name, request, timeout_s).success

    # --------------------------------------------------------------- parameters
    def list_parameters(self, node: str) -> list[str]:
        return sorted(
            self.call(ListParameters, f"{node}/list_parameters", ListParameters.Request(), 9.0, attempts=3).result.names
        )

    def describe_parameters(self, node: str, names: list[str]) -> list[Any]:
        return list(
            self.call(
                DescribeParameters,
                f"{node}/describe_parameters",
                DescribeParameters.Request(names=names),
                9.0,
                attempts=3,
            ).descriptors
        )

    def get_parameters(self, node: str, names: list[str]) -> list[Any]:
        return list(
            self.call(
                GetParameters, f"{node}/get_parameters", GetParameters.Request(names=names), 9.0, attempts=3
            ).values
        )

    def set_parameter(self, node: str, parameter: ParameterMsg) -> tuple[bool, str]:
        self.settle(node, SetParameters, f"{node}/set_parameters")
        response = self.call(
            SetParameters, f"{node}/set_parameters", SetParameters.Request(parameters=[parameter]), timeout_s=30.0
        )
        result = response.results[0]
        return result.successful, result.reason
