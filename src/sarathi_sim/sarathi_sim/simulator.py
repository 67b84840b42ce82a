"""The simulated robot: MuJoCo physics, the arm server and the hand server (no ROS).

`Simulator.cycle` runs one interpolation cycle: the servers take in their due
commands, the arm server sends its state (the measurement of the previous
cycle), both step their motion profiles, then the physics follows the new
set-points (interpolated linearly over the cycle's physics steps) and the
servers take its measurement. Tests call `cycle` directly (no real time); the node
calls it from its real-time loop and passes `wait` as the loop's sleep, so
datagrams are read (and pings answered) while the loop sleeps.

The arm is every actuated joint of the URDF that is not one of `HAND_JOINTS`;
the hand server runs only when the URDF has all seven SDH joints.
"""

from __future__ import annotations

import dataclasses
import math
import selectors
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sarathi_sim.physics import Physics, PhysicsOptions, read_urdf_joints
from sarathi_sim.servers import HAND_JOINTS, ArmServer, ArmServerOptions, HandServer, HandServerOptions, LinkOptions

FAULTS = ("drop_link", "delay_link", "freeze_joint", "push", "attach_payload", "clear")


class FaultError(ValueError):
    """A fault request that cannot be applied (its message says why)."""


#: The package that ships the lab robot's description, and the file's name in its ``urdf/`` folder.
ROBOT_DESCRIPTION_PACKAGE = "sarathi_robot_kuka"
ROBOT_DESCRIPTION_FILE = "kr5_sixx_r850_sdh.urdf"


def default_urdf() -> Path:
    """The KR5 sixx R850 + SDH description of sarathi_robot_kuka (it may not exist yet).

    The URDF is data of the robot package, so it is found as data, without
    importing that package's Python code (the simulator stands in for the lab's
    servers and must not share code with their client). First through the ament
    index, which the sourced workspace puts on AMENT_PREFIX_PATH: in the package's
    share directory (``share/sarathi_robot_kuka/urdf/``, where an install that
    ships the URDF puts it), else next to the ``package.xml`` that share directory
    links to (colcon's ``--symlink-install``, which ``./sarathi`` uses, links it to
    the source package, whose ``urdf/`` holds the file). Without a sourced
    workspace (plain pytest on the source tree): the sibling package in ``src/``.
    Returns the first candidate that exists, else the last one (so that the error
    names a path).
    """
    candidates = []
    share = _package_share(ROBOT_DESCRIPTION_PACKAGE)
    if share is not None:
        candidates.append(share / "urdf" / ROBOT_DESCRIPTION_FILE)
        manifest = share / "package.xml"
        if manifest.is_symlink():
            candidates.append(manifest.resolve().parent / "urdf" / ROBOT_DESCRIPTION_FILE)
    # src/sarathi_sim/sarathi_sim/simulator.py -> src/sarathi_robot_kuka/urdf/
    candidates.append(Path(__file__).resolve().parents[2] / ROBOT_DESCRIPTION_PACKAGE / "urdf" / ROBOT_DESCRIPTION_FILE)
    return next((path for path in candidates if path.is_file()), candidates[-1])


def _package_share(package: str) -> Path | None:
    """The share directory of `package` in the ament index (None: not there, or no ament index)."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError):
        return None


@dataclasses.dataclass(frozen=True)
class SimulatorOptions:
    """Everything the simulator can be told (units in the names).

    Attributes:
        urdf: robot description; "" means `default_urdf`.
        arm_port, hand_port: UDP ports on 127.0.0.1 (0: any free port).
        cycle_s: interpolation cycle, s; a multiple of the physics time step.
        encoder_noise_rad: std of the encoder noise, rad.
        delay_s, delay_jitter_s: delay of received datagrams, s (see servers.Link).
        loss_probability: chance of losing a datagram, each direction.
        seed: seed of every random imperfection.
        max_late_cycles: unanswered states in a row tolerated before link_lost.
        kp, kv: PD gains per unit joint inertia, 1/s^2 and 1/s (see physics).
        following_error_rad: set-point distance that stops the arm.
        initial_position_rad: start position of every actuated joint (URDF order);
            empty: zero, clamped into the limits.
    """

    urdf: str = ""
    arm_port: int = 49152
    hand_port: int = 49153
    cycle_s: float = 0.004
    encoder_noise_rad: float = 0.0
    delay_s: float = 0.0
    delay_jitter_s: float = 0.0
    loss_probability: float = 0.0
    seed: int = 0
    max_late_cycles: int = 25
    kp: float = 10000.0
    kv: float = 200.0
    following_error_rad: float = 0.1
    initial_position_rad: tuple[float, ...] = ()

    @property
    def link(self) -> LinkOptions:
        return LinkOptions(self.loss_probability, self.delay_s, self.delay_jitter_s)


@dataclasses.dataclass(frozen=True)
class GroundTruth:
    """The true state at the end of a cycle; arrays in `Simulator.joint_names` order."""

    stamp_s: float
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class Simulator:
    """Physics plus servers, stepped one cycle at a time.

    Args:
        options: see `SimulatorOptions`; None means the defaults.
        clock: time source of the link delays, s. None: simulation time (for
            stepping without real time); the node passes `time.monotonic`.
    """

    def __init__(self, options: SimulatorOptions | None = None, clock: Callable[[], float] | None = None) -> None:
        self.options = options or SimulatorOptions()
        o = self.options
        urdf = Path(o.urdf) if o.urdf else default_urdf()
        if not urdf.is_file():
            raise FileNotFoundError(f"no robot description at {urdf}")
        physics_options = PhysicsOptions(kp=o.kp, kv=o.kv)
        names = _movable_joint_names(urdf)
        self.has_hand = all(name in names for name in HAND_JOINTS)
        self.arm_joints = tuple(n for n in names if not (self.has_hand and n in HAND_JOINTS))
        if self.has_hand and self.arm_joints:
            # the payload hangs on the flange: a link called so, or the last arm joint's child
            physics_options = dataclasses.replace(physics_options, payload_link=_flange(urdf, self.arm_joints[-1]))
        self.physics = Physics(urdf, physics_options)
        p = self.physics
        substeps = o.cycle_s / p.options.timestep_s
        if o.cycle_s <= 0.0 or abs(substeps - round(substeps)) > 1e-6:
            raise ValueError(f"cycle_s {o.cycle_s} must be a multiple of the physics step {p.options.timestep_s} s")
        self.substeps = int(round(substeps))
        self.joint_names = p.joint_names
        if o.initial_position_rad:
            if len(o.initial_position_rad) != p.dof:
                raise ValueError(f"initial_position_rad needs {p.dof} values ({', '.join(p.joint_names)})")
            start = np.clip(np.asarray(o.initial_position_rad, dtype=float), p.lower, p.upper)
        else:
            start = np.clip(np.zeros(p.dof), p.lower, p.upper)
        p.reset(start)
        self.clock = clock or (lambda: self.physics.time_s)
        arm_rng, hand_rng = np.random.default_rng(o.seed).spawn(2)
        self._arm_index = np.array([p.joint_index(n) for n in self.arm_joints], dtype=int)
        # empty without a hand, as the arm's is without arm joints
        self._hand_index = np.array([p.joint_index(n) for n in HAND_JOINTS] if self.has_hand else [], dtype=int)
        self.arm: ArmServer | None = None
        self.hand: HandServer | None = None
        try:
            if self.arm_joints:
                i = self._arm_index
                self.arm = ArmServer(
                    self.arm_joints,
                    start[i],
                    p.lower[i],
                    p.upper[i],
                    p.velocity_limit[i],
                    ArmServerOptions(
                        port=o.arm_port,
                        cycle_s=o.cycle_s,
                        max_late_cycles=o.max_late_cycles,
                        encoder_noise_rad=o.encoder_noise_rad,
                        following_error_rad=o.following_error_rad,
                        link=o.link,
                    ),
                    arm_rng,
                    self.clock,
                )
            if self.has_hand:
                i = self._hand_index
                self.hand = HandServer(
                    start[i],
                    p.lower[i],
                    p.upper[i],
                    p.velocity_limit[i],
                    HandServerOptions(
                        port=o.hand_port, cycle_s=o.cycle_s, encoder_noise_rad=o.encoder_noise_rad, link=o.link
                    ),
                    hand_rng,
                    self.clock,
                )
        except OSError:
            self.close()
            raise
        self._command = start.copy()
        self._command_velocity = np.zeros(p.dof)
        self._lock = threading.RLock()
        self._selector = selectors.SelectSelector()  # select(): microsecond timeouts (epoll rounds up to ms)
        for server in (self.arm, self.hand):
            if server is not None:
                self._selector.register(server.link.socket, selectors.EVENT_READ, server)
        self.cycles = 0
        self.ground_truth = self._truth()

    # ------------------------------------------------------------------ cycle
    def cycle(self) -> None:
        """One interpolation cycle: commands in and the arm state out, profiles, physics, measurement."""
        with self._lock:
            p = self.physics
            command = self._command.copy()
            velocity = np.zeros(p.dof)
            if self.arm is not None:
                command[self._arm_index], velocity[self._arm_index] = self.arm.begin_cycle()
            if self.hand is not None:
                command[self._hand_index], velocity[self._hand_index] = self.hand.begin_cycle()
            previous = self._command
            acceleration = (velocity - self._command_velocity) / self.options.cycle_s
            for k in range(1, self.substeps + 1):
                p.set_command(previous + (command - previous) * (k / self.substeps), velocity, acceleration)
                p.step(1)
            self._command, self._command_velocity = command, velocity
            q, torque = p.q, p.torque
            if self.arm is not None:
                self.arm.end_cycle(p.time_s, q[self._arm_index], torque[self._arm_index])
            if self.hand is not None:
                self.hand.end_cycle(q[self._hand_index], p.qdot[self._hand_index])
            self.cycles += 1
            self.ground_truth = self._truth()

    def poll(self) -> None:
        """Read both sockets now (pings and due hand requests are answered at once)."""
        with self._lock:
            for server in (self.arm, self.hand):
                if server is not None:
                    server.poll()

    def wait(self, timeout_s: float) -> None:
        """Sleep up to `timeout_s`, reading datagrams as they arrive (the real-time loop's sleep)."""
        end = time.perf_counter() + timeout_s
        while True:
            left = end - time.perf_counter()
            if left <= 0.0:
                return
            if self._selector.select(left):
                self.poll()

    def close(self) -> None:
        for server in (self.arm, self.hand):
            if server is not None:
                server.close()
        if hasattr(self, "_selector"):
            self._selector.close()

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ adjustments
    def configure(
        self,
        encoder_noise_rad: float | None = None,
        delay_s: float | None = None,
        delay_jitter_s: float | None = None,
        loss_probability: float | None = None,
        max_late_cycles: int | None = None,
    ) -> None:
        """Change the imperfections while running (None: leave as is)."""
        with self._lock:
            changes: dict[str, Any] = {
                k: v
                for k, v in dict(
                    encoder_noise_rad=encoder_noise_rad,
                    delay_s=delay_s,
                    delay_jitter_s=delay_jitter_s,
                    loss_probability=loss_probability,
                    max_late_cycles=max_late_cycles,
                ).items()
                if v is not None
            }
            self.options = dataclasses.replace(self.options, **changes)
            if self.arm is not None:
                self.arm.configure(
                    max_late_cycles=self.options.max_late_cycles,
                    encoder_noise_rad=self.options.encoder_noise_rad,
                    link=self.options.link,
                )
            if self.hand is not None:
                self.hand.configure(encoder_noise_rad=self.options.encoder_noise_rad, link=self.options.link)

    def inject_fault(
        self, fault: str, target: str = "", value: float = 0.0, vector: Sequence[float] = (), duration_s: float = 0.0
    ) -> str:
        """Apply one fault (see sarathi_msgs/srv/InjectFault); returns what was done, raises FaultError."""
        with self._lock:
            try:
                return self._inject(fault, target, value, tuple(vector), duration_s)
            except ValueError as exc:
                raise FaultError(str(exc)) from None

    def _inject(self, fault: str, target: str, value: float, vector: tuple[float, ...], duration_s: float) -> str:
        if not math.isfinite(value) or not math.isfinite(duration_s):
            raise FaultError("value and duration_s must be finite")
        if fault in ("drop_link", "delay_link"):
            server = self._server(target)
            if fault == "drop_link":
                server.link.down = value != 0.0
                return f"{target or 'arm'} link {'dropped' if server.link.down else 'restored'}"
            if value < 0.0:
                raise FaultError("delay_link needs a delay >= 0 s in value")
            server.link.extra_delay_s = value
            return f"{target or 'arm'} link delayed by {value:g} s"
        if fault == "freeze_joint":
            index = self.physics.joint_index(target)
            self.physics.freeze(target, value != 0.0)
            if self.arm is not None and target in self.arm_joints:
                arm_index = self.arm_joints.index(target)
                others = self.arm.frozen - {arm_index}
                self.arm.frozen = others | {arm_index} if value != 0.0 else others
            held = self.physics.q[index]
            return f"joint {target} frozen at {held:.4f}" if value != 0.0 else f"joint {target} released"
        if fault == "push":
            self.physics.push(target, vector, duration_s)
            return f"pushing {target} with {list(vector)} N for {duration_s:g} s"
        if fault == "attach_payload":
            offset = vector or (0.0, 0.0, 0.0)
            self.physics.attach_payload(value, offset)
            return (
                f"payload {value:g} kg at {list(offset)} m on {self.physics.payload_link}"
                if value > 0.0
                else "payload removed"
            )
        if fault == "clear":
            self.physics.clear_faults()
            for each in (self.arm, self.hand):
                if each is not None:
                    each.link.clear_faults()
            if self.arm is not None:
                self.arm.frozen = frozenset()
            return "every fault cleared (an arm error stays until the client sends reset)"
        raise FaultError(f"unknown fault '{fault}'; faults: {', '.join(FAULTS)}")

    def _server(self, target: str) -> ArmServer | HandServer:
        name = target or "arm"
        servers: dict[str, ArmServer | HandServer | None] = {"arm": self.arm, "hand": self.hand}
        if name not in servers:
            raise FaultError(f"unknown link '{target}'; links: arm, hand")
        server = servers[name]
        if server is None:
            raise FaultError(f"this robot has no {name} server")
        return server

    def _truth(self) -> GroundTruth:
        p = self.physics
        return GroundTruth(p.time_s, self.joint_names, p.q, p.qdot, p.torque)


def _movable_joint_names(urdf: Path) -> list[str]:
    return [j.name for j in read_urdf_joints(urdf.read_text()) if j.mimic is None]


def _flange(urdf: Path, last_arm_joint: str) -> str:
    links = {link.get("name") for link in ET.fromstring(urdf.read_text()).iter("link")}
    for name in ("flange", "tool0"):
        if name in links:
            return name
    return next(j.child for j in read_urdf_joints(urdf.read_text()) if j.name == last_arm_joint)
