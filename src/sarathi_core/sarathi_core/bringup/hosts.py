"""One Sarathi system across several hosts: a config's ``host:`` section, its DDS set-up, and the
hello protocol by which the hosts' lifecycle managers find and watch each other.

A host config names this host, its address on the robot network and its peers::

    host:
      name: cell                     # this host
      address: 10.77.0.1             # its address on the network between the hosts
      peers: {server: 10.77.0.2}     # every other host: name -> address (or address:hello_port)
      domain_id: 0                   # optional: the ROS_DOMAIN_ID of every host (default: the environment's)
      discovery_range: SYSTEM_DEFAULT
      hello_port: 7399               # UDP, on `address`: the managers' hello (not DDS)
      peer_timeout_s: 30             # longest wait at start for every peer to answer
      peer_lease_s: 0.5              # a peer silent this long is lost: its components are reported

DDS (``discovery_range``):

- ``SYSTEM_DEFAULT`` (default): a Fast DDS profile generated here, no multicast, discovery by unicast
  to the initial peers (127.0.0.1 and each peer's address), UDP only (shared memory off, so nothing
  passes between hosts but through the network), sockets only on loopback and ``address``.
- ``LOCALHOST`` / ``SUBNET``: rmw_fastrtps's own modes with the peers as ``ROS_STATIC_PEERS``
  (LOCALHOST: no multicast; both keep shared memory within a host).

The hello is a JSON datagram on ``hello_port``: a manager asks each peer every ``peer_lease_s / 5``
and answers with its host name, domain id, config and its components' states. At start it tells
a peer that does not answer, one on another domain id and a component named on two hosts apart,
before anything starts; while running it tells when a peer is lost and when it is back.

Pure Python (no rclpy).
"""

from __future__ import annotations

import dataclasses
import ipaddress
import json
import os
import pathlib
import socket
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from typing import Any

from sarathi_core.framework.errors import ConfigError, ErrorCode, SarathiError

HELLO_PORT = 7399
PROTOCOL = 1
RANGES = ("SYSTEM_DEFAULT", "LOCALHOST", "SUBNET")
#: a host environment variable: the config of this host, for every ./sarathi command run on it
HOST_CONFIG_ENV = "SARATHI_HOST_CONFIG"
_KEYS = {
    "name",
    "address",
    "peers",
    "domain_id",
    "discovery_range",
    "hello_port",
    "peer_timeout_s",
    "peer_lease_s",
}
#: the Fast DDS file a generated profile extends (FASTRTPS_DEFAULT_PROFILES_FILE before it was generated)
_BASE_ENV = "SARATHI_FASTDDS_BASE_FILE"
_FASTDDS_NS = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"
#: how long a manager that refuses its peers still answers them, s
_LINGER_S = 3.0
#: DDS participants one host may run (each process one): the initial peers' port range
_PARTICIPANTS_PER_HOST = 64


@dataclasses.dataclass(frozen=True)
class Peer:
    name: str
    address: str
    hello_port: int = HELLO_PORT


@dataclasses.dataclass(frozen=True)
class HostConfig:
    """This host in a system split across hosts (see the module docstring); times in s."""

    name: str
    address: str
    peers: tuple[Peer, ...]
    domain_id: int | None = None
    discovery_range: str = "SYSTEM_DEFAULT"
    hello_port: int = HELLO_PORT
    peer_timeout_s: float = 30.0
    peer_lease_s: float = 0.5

    def effective_domain_id(self, environ: Mapping[str, str] | None = None) -> int:
        if self.domain_id is not None:
            return self.domain_id
        value = (os.environ if environ is None else environ).get("ROS_DOMAIN_ID", "") or "0"
        try:
            return int(value)
        except ValueError:
            raise ConfigError(
                f"ROS_DOMAIN_ID={value!r} is not a number", hint="a domain id is 0..232, e.g. ROS_DOMAIN_ID=0"
            ) from None


def parse_host(entry: Any, source: str) -> HostConfig:
    """The ``host:`` section of a config. Raises ConfigError with the place and a hint."""
    if not isinstance(entry, dict):
        raise ConfigError(
            f"{source}: host must be a mapping (name, address, peers)",
            hint="for example: host: {name: cell, address: 10.77.0.1, peers: {server: 10.77.0.2}}",
        )
    unknown = sorted(set(map(str, entry)) - _KEYS)
    if unknown:
        raise ConfigError(
            f"{source}: unknown key(s) {', '.join(unknown)} in host", hint=f"allowed there: {', '.join(sorted(_KEYS))}"
        )
    name = entry.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{source}: host.name must name this host", hint="for example: name: cell")
    address = _address(entry.get("address"), f"{source}: host.address")
    peers_raw = entry.get("peers")
    if not isinstance(peers_raw, dict) or not peers_raw:
        raise ConfigError(
            f"{source}: host.peers must map each other host's name to its address",
            hint="for example: peers: {server: 10.77.0.2}",
        )
    hello_port = _port(entry.get("hello_port", HELLO_PORT), f"{source}: host.hello_port")
    peers = []
    for peer_name, value in peers_raw.items():
        where = f"{source}: host.peers.{peer_name}"
        text = str(value)
        host, _, port = text.partition(":")
        peers.append(Peer(str(peer_name), _address(host, where), _port(int(port), where) if port else hello_port))
        if str(peer_name) == name:
            raise ConfigError(f"{where}: a peer has this host's own name", hint="give every host its own name")
    domain_id = entry.get("domain_id")
    if domain_id is not None and (
        not isinstance(domain_id, int) or isinstance(domain_id, bool) or not 0 <= domain_id <= 232
    ):
        raise ConfigError(f"{source}: host.domain_id must be 0..232", hint="the same domain_id on every host")
    discovery_range = str(entry.get("discovery_range", "SYSTEM_DEFAULT")).upper()
    if discovery_range not in RANGES:
        raise ConfigError(
            f"{source}: host.discovery_range {discovery_range!r} is not one of {', '.join(RANGES)}",
            hint="SYSTEM_DEFAULT: unicast to the peers, no multicast, no shared memory (recommended)",
        )
    timeouts = {}
    for key, default, low in (("peer_timeout_s", 30.0, 0.5), ("peer_lease_s", 0.5, 0.05)):
        value = entry.get(key, default)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or value < low:
            raise ConfigError(f"{source}: host.{key} must be a number of seconds >= {low}", hint=f"{key}: {default}")
        timeouts[key] = float(value)
    return HostConfig(name, address, tuple(peers), domain_id, discovery_range, hello_port, **timeouts)


def _address(value: Any, where: str) -> str:
    try:
        return str(ipaddress.IPv4Address(str(value)))
    except ValueError:
        raise ConfigError(
            f"{where}: {value!r} is not an IPv4 address",
            hint="give the host's address on the network between the hosts",
        ) from None


def _port(value: Any, where: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= 65535:
        raise ConfigError(f"{where}: {value!r} is not a UDP port", hint=f"1..65535, default {HELLO_PORT}")
    return value


# --------------------------------------------------------------------------- DDS set-up
def fastdds_profile(host: HostConfig, base: str | None = None) -> str:
    """The Fast DDS XML of `host` (SYSTEM_DEFAULT): `base`'s settings (config/fastdds.xml: log, library
    settings) plus a default participant profile: unicast discovery to loopback and every peer, no
    multicast, UDP only on loopback and `host.address`."""
    ET.register_namespace("", _FASTDDS_NS)
    root = ET.fromstring(base) if base else ET.Element(f"{{{_FASTDDS_NS}}}dds")

    def sub(parent: ET.Element, tag: str, text: str | None = None, **attributes: str) -> ET.Element:
        element = ET.SubElement(parent, f"{{{_FASTDDS_NS}}}{tag}", attributes)
        element.text = text
        return element

    def udpv4(parent: ET.Element, address: str) -> None:
        sub(sub(sub(parent, "locator"), "udpv4"), "address", address)

    profiles = sub(root, "profiles")
    descriptors = sub(profiles, "transport_descriptors")
    shm = sub(descriptors, "transport_descriptor")
    sub(shm, "transport_id", "sarathi_hosts_shm")
    sub(shm, "type", "SHM")
    transport = sub(descriptors, "transport_descriptor")
    sub(transport, "transport_id", "sarathi_hosts_udp")
    sub(transport, "type", "UDPv4")
    sub(transport, "maxInitialPeersRange", str(_PARTICIPANTS_PER_HOST))
    allowed = sub(transport, "interfaceWhiteList")
    for address in ("127.0.0.1", host.address):
        sub(allowed, "address", address)
    participant = sub(profiles, "participant", profile_name="sarathi_host", is_default_profile="true")
    rtps = sub(participant, "rtps")
    builtin = sub(rtps, "builtin")
    # a unicast locator of any address (port from the domain id) and none for multicast: no multicast
    sub(sub(sub(builtin, "metatrafficUnicastLocatorList"), "locator"), "udpv4")
    peers = sub(builtin, "initialPeersList")
    for address in ("127.0.0.1", *(p.address for p in host.peers)):
        udpv4(peers, address)
    transports = sub(rtps, "userTransports")
    sub(transports, "transport_id", "sarathi_hosts_shm")
    sub(transports, "transport_id", "sarathi_hosts_udp")
    sub(rtps, "useBuiltinTransports", "false")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def host_environment(host: HostConfig, profile_dir: pathlib.Path, environ: Mapping[str, str] | None = None) -> dict:
    """The environment variables every process of `host` needs (the profile written under `profile_dir`)."""
    environ = os.environ if environ is None else environ
    env = {
        "ROS_DOMAIN_ID": str(host.effective_domain_id(environ)),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": host.discovery_range,
    }
    if host.discovery_range == "SYSTEM_DEFAULT":
        # the settings every Sarathi process has (config/fastdds.xml), not a profile generated before
        base_path = environ.get(_BASE_ENV) or environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")
        base = pathlib.Path(base_path).read_text() if base_path and pathlib.Path(base_path).is_file() else None
        env[_BASE_ENV] = base_path
        text = fastdds_profile(host, base)
        profile_dir.mkdir(parents=True, exist_ok=True)
        path = profile_dir / f"fastdds-{host.name}.xml"
        if not path.exists() or path.read_text() != text:
            partial = path.with_suffix(f".{os.getpid()}.tmp")
            partial.write_text(text)
            partial.replace(path)
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path)
        env["ROS_STATIC_PEERS"] = ""
    else:
        env["ROS_STATIC_PEERS"] = ";".join(p.address for p in host.peers)
    return env


# --------------------------------------------------------------------------- hello
@dataclasses.dataclass
class PeerState:
    peer: Peer
    answer: dict | None = None  # the latest hello answer
    seen: float = 0.0  # time.monotonic() of it
    lost: bool = False


class HostError(SarathiError):
    """A host of a split system that cannot be used as configured."""

    default_code = ErrorCode.INVALID_REQUEST


def ask(peer_address: str, port: int, question: Mapping[str, Any], timeout_s: float = 0.5) -> dict | None:
    """One hello to (`peer_address`, `port`); its answer, or None if none came within `timeout_s`."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(timeout_s)
        try:
            sock.sendto(json.dumps(dict(question)).encode(), (peer_address, port))
            data, _ = sock.recvfrom(65536)
            answer = json.loads(data)
        except (OSError, ValueError):
            return None
    return answer if isinstance(answer, dict) and answer.get("sarathi") == PROTOCOL else None


class HelloService:
    """Answers the peers' hellos and watches them (a thread each). `describe()` gives this host's
    answer (its components' states); `on_lost(peer, answer)` / `on_back(peer, answer)` are called
    from the watch thread when a peer falls silent for `peer_lease_s` and when it answers again."""

    def __init__(
        self,
        host: HostConfig,
        describe: Callable[[], dict],
        on_lost: Callable[[Peer, dict], None] | None = None,
        on_back: Callable[[Peer, dict], None] | None = None,
    ) -> None:
        self.host = host
        self._describe = describe
        self._on_lost, self._on_back = on_lost, on_back
        self.peers = {p.name: PeerState(p) for p in host.peers}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host.address, host.hello_port))
        except OSError as exc:
            self._sock.close()
            raise HostError(
                f"host {host.name}: cannot listen on {host.address}:{host.hello_port} (UDP): {exc.strerror}",
                hint="is this the host's address (ip -4 addr)? is another './sarathi up' of this host running?",
                code=ErrorCode.NOT_READY,
            ) from exc
        self._sock.settimeout(0.1)
        self._threads = [threading.Thread(target=self._serve, name="hello-serve", daemon=True)]

    def answer(self) -> dict:
        return {"sarathi": PROTOCOL, "host": self.host.name, "address": self.host.address, **self._describe()}

    def start(self) -> None:
        for thread in self._threads:
            thread.start()

    def close(self) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._sock.close()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                data, sender = self._sock.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            try:
                question = json.loads(data)
            except ValueError:
                continue
            if not isinstance(question, dict) or question.get("sarathi") != PROTOCOL:
                continue
            try:
                self._sock.sendto(json.dumps(self.answer()).encode(), sender)
            except OSError:
                pass  # the link is down: the peer's watch notices

    # ------------------------------------------------------------------ start
    def meet_peers(self) -> dict[str, dict]:
        """Wait (<= peer_timeout_s) until every peer answers; check domain ids and components.

        Raises:
            HostError: a peer that does not answer, one on another domain id, a component on two hosts.
        """
        deadline = time.monotonic() + self.host.peer_timeout_s
        mine = self.answer()
        waiting = dict(self.peers)
        while waiting:
            for name, state in list(waiting.items()):
                answer = ask(state.peer.address, state.peer.hello_port, mine, timeout_s=0.3)
                if answer is not None:
                    state.answer, state.seen = answer, time.monotonic()
                    del waiting[name]
            if waiting and time.monotonic() > deadline:
                peer = next(iter(waiting.values())).peer
                raise HostError(
                    f"host {self.host.name}: peer {peer.name} ({peer.address}) does not answer "
                    f"after {self.host.peer_timeout_s:.0f} s (UDP {peer.hello_port})",
                    hint=f"start './sarathi up --config <{peer.name}'s config>' on {peer.name}; check the address "
                    f"(ping {peer.address}), that the firewall lets UDP {peer.hello_port} and the DDS ports "
                    "through (docs/two-hosts.md), and the peers of its config",
                    code=ErrorCode.TIMEOUT,
                )
            if waiting:
                time.sleep(0.2)
        answers = {name: state.answer or {} for name, state in self.peers.items()}
        try:
            check_peers(self.host.name, mine, answers)
        except HostError:
            time.sleep(_LINGER_S)  # still answering: the peer comes to the same verdict, not to a timeout
            raise
        return answers

    # ------------------------------------------------------------------ watch
    def watch(self) -> None:
        """From now on, hello every peer every peer_lease_s / 5 and report lost and returning peers."""
        thread = threading.Thread(target=self._watch, name="hello-watch", daemon=True)
        self._threads.append(thread)
        thread.start()

    def _watch(self) -> None:
        period = self.host.peer_lease_s / 5
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.settimeout(period)
            by_address = {(s.peer.address, s.peer.hello_port): s for s in self.peers.values()}
            question = json.dumps({"sarathi": PROTOCOL, "host": self.host.name}).encode()
            next_ask = last_turn = time.monotonic()
            while not self._stop.is_set():
                now = time.monotonic()
                if now >= next_ask:
                    for state in self.peers.values():
                        try:
                            sock.sendto(question, (state.peer.address, state.peer.hello_port))
                        except OSError:
                            pass  # network unreachable: the lease runs out
                    next_ask = now + period
                self._read_answers(sock, by_address)
                # a turn of this loop that came late (this process starved of CPU): the answers that
                # came meanwhile are read first; judged only on a turn in time, lest our own stall
                # look like the peers' silence
                now = time.monotonic()
                if now - last_turn < self.host.peer_lease_s / 2:
                    self._judge(now)
                last_turn = now

    def _read_answers(self, sock: socket.socket, by_address: dict) -> None:
        """Every answer that has come (waiting up to the socket's timeout for the first)."""
        blocking = True
        while True:
            try:
                if not blocking:
                    sock.setblocking(False)
                data, sender = sock.recvfrom(65536)
                answer = json.loads(data)
            except (TimeoutError, BlockingIOError):
                break
            except ValueError:
                continue
            except OSError:
                time.sleep(self.host.peer_lease_s / 5)
                break
            finally:
                if not blocking:
                    sock.settimeout(self.host.peer_lease_s / 5)
            blocking = False
            state = by_address.get(sender)
            if state is not None and isinstance(answer, dict):
                with self._lock:
                    state.answer, state.seen = answer, time.monotonic()

    def _judge(self, now: float) -> None:
        for state in self.peers.values():
            silent = now - state.seen > self.host.peer_lease_s
            if silent and not state.lost:
                state.lost = True
                if self._on_lost is not None:
                    self._on_lost(state.peer, state.answer or {})
            elif not silent and state.lost:
                state.lost = False
                if self._on_back is not None:
                    self._on_back(state.peer, state.answer or {})

    def components(self) -> dict[str, str]:
        """Component -> host of every host that has answered (this one included)."""
        found = {name: self.host.name for name in self._describe().get("components", {})}
        with self._lock:
            for state in self.peers.values():
                for name in (state.answer or {}).get("components", {}):
                    found.setdefault(name, state.peer.name)
        return found


def check_peers(host: str, mine: Mapping[str, Any], answers: Mapping[str, Mapping[str, Any]]) -> None:
    """Refuse peers on another domain id, and a component named on two hosts. Raises HostError."""
    for peer, answer in answers.items():
        if answer.get("domain_id") != mine.get("domain_id"):
            raise HostError(
                f"host {peer} runs on ROS_DOMAIN_ID={answer.get('domain_id')}, "
                f"this host ({host}) on {mine.get('domain_id')}: their components would never meet",
                hint="give every host's config the same host.domain_id (or start each with the same ROS_DOMAIN_ID)",
            )
    owner = {name: host for name in mine.get("components", {})}
    for peer, answer in answers.items():
        for name in answer.get("components", {}):
            if name in owner:
                first = f"{host} ({mine.get('config', '?')})" if owner[name] == host else owner[name]
                raise HostError(
                    f"component {name} is named on two hosts: {first} and {peer} ({answer.get('config', '?')})",
                    hint=f"list {name} in one host's config only (the cell's components next to the robot, "
                    "planning on the server: see config/cell.yaml and config/server.yaml)",
                )
            owner[name] = peer


def lookup_table(host: HostConfig, timeout_s: float = 0.5) -> dict[str, str]:
    """Component -> host, asked of this host's manager and every peer's (those that answer)."""
    found: dict[str, str] = {}
    question = {"sarathi": PROTOCOL, "host": f"{host.name}-status"}
    for name, address, port in [(host.name, host.address, host.hello_port)] + [
        (p.name, p.address, p.hello_port) for p in host.peers
    ]:
        answer = ask(address, port, question, timeout_s)
        for component in (answer or {}).get("components", {}):
            found.setdefault(component, name)
    return found


def load_host(path: str | os.PathLike) -> HostConfig:
    """The ``host:`` section of the config file at `path`. Raises ConfigError."""
    import yaml

    try:
        data = yaml.safe_load(pathlib.Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(
            f"{HOST_CONFIG_ENV}={path}: cannot read it as a config ({exc})",
            hint="point it at this host's config, e.g. config/server.yaml",
        ) from exc
    if not isinstance(data, dict) or data.get("host") is None:
        raise ConfigError(
            f"{HOST_CONFIG_ENV}={path} has no host: section",
            hint="point it at this host's config, e.g. config/cell.yaml",
        )
    return parse_host(data["host"], str(path))


def host_from_environment(profile_dir: pathlib.Path) -> HostConfig | None:
    """If $SARATHI_HOST_CONFIG names this host's config: its host, its DDS environment applied to
    os.environ (before rclpy starts), so that a command run on the host meets the system."""
    path = os.environ.get(HOST_CONFIG_ENV, "")
    if not path:
        return None
    host = load_host(path)
    os.environ.update(host_environment(host, profile_dir))
    return host
