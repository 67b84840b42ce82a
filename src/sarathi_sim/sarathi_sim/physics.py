"""MuJoCo physics of a robot read from its URDF (no ROS).

The URDF is loaded with `mujoco.MjSpec` after removing its meshes (visual
geometry and mesh collision shapes: the simulator needs only the dynamics, and
``package://`` mesh paths do not resolve outside ROS). Then, per movable joint
that is not a mimic joint, a position actuator is added (a stiff PD), a URDF
``<mimic>`` becomes a joint equality (MuJoCo's URDF reader does that), gravity is
on, contacts are off (no scene, and finger links touching the palm would only add
noise), and the time step is 1 ms with the implicit-fast integrator.

Control law per actuated joint i, evaluated every physics step::

    tau_i = kp_i (q_set - q) + kv_i (qdot_set - qdot) + [M(q) qddot_set]_i + bias_i(q, qdot)

where ``bias`` is MuJoCo's ``qfrc_bias`` (gravity, Coriolis and centrifugal
torques) at the current state and ``M`` the joint-space inertia matrix (mimic
joints take ``multiplier`` times their source joint's acceleration, and add
``multiplier`` times their own term to it). The feed-forward is exact (the model
knows its own payload) and goes in through the actuator's ctrl, so the actuator
force is the full motor torque (a payload shows in it). Gains are
normalised by the joint's inertia at the model's zero position (``dof_M0``, plus
``multiplier^2`` times that of its mimic joints):
``kp_i = kp * M0_i``, ``kv_i = kv * M0_i``, so `PhysicsOptions.kp` (1/s^2) and
`PhysicsOptions.kv` (1/s) set one bandwidth for heavy arm joints and light finger
joints alike.

Joint arrays are in URDF order of the actuated joints (`Physics.joint_names`).
Units: rad (m for prismatic joints), rad/s, N m (N), N, kg, m, s.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

logger = logging.getLogger(__name__)

PAYLOAD_BODY = "sarathi_payload"
_PAYLOAD_RADIUS_M = 0.03  # the payload's inertia is that of a solid sphere of this radius
_MOVABLE = ("revolute", "continuous", "prismatic")


@dataclasses.dataclass(frozen=True)
class JointInfo:
    """One movable URDF joint. Limits in rad (m), rad/s (m/s), N m (N); inf when absent."""

    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    velocity: float
    effort: float
    mimic: tuple[str, float, float] | None = None  # (source joint, multiplier, offset)


def _limit_value(limit: ET.Element | None, key: str, default: float) -> float:
    """Attribute `key` of a URDF ``<limit>`` element as a number; `default` where it is absent."""
    value = None if limit is None else limit.get(key)
    return default if value is None else float(value)


def read_urdf_joints(urdf_text: str) -> list[JointInfo]:
    """The movable joints of a URDF, in document order (mimic joints included)."""
    root = ET.fromstring(urdf_text)
    joints = []
    for element in root.iter("joint"):
        kind = element.get("type", "")
        parent, child = element.find("parent"), element.find("child")
        if kind not in _MOVABLE or parent is None:  # skip fixed and transmission joints
            continue
        if child is None:
            raise ValueError(f"URDF joint '{element.get('name', '')}' has a <parent> but no <child>")
        limit = element.find("limit")
        lower, upper = (
            (-math.inf, math.inf)
            if kind == "continuous"
            else (_limit_value(limit, "lower", -math.inf), _limit_value(limit, "upper", math.inf))
        )
        velocity = _limit_value(limit, "velocity", math.inf) or math.inf
        mimic = element.find("mimic")
        joints.append(
            JointInfo(
                name=element.get("name", ""),
                type=kind,
                parent=parent.get("link", ""),
                child=child.get("link", ""),
                lower=lower,
                upper=upper,
                velocity=velocity,
                effort=_limit_value(limit, "effort", math.inf) or math.inf,
                mimic=None
                if mimic is None
                else (mimic.get("joint", ""), float(mimic.get("multiplier", 1.0)), float(mimic.get("offset", 0.0))),
            )
        )
    return joints


def strip_meshes(urdf_text: str) -> str:
    """The URDF without visual elements and mesh collision shapes (see the module docstring)."""
    root = ET.fromstring(urdf_text)
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            if collision.find("geometry/mesh") is not None:
                link.remove(collision)
    return ET.tostring(root, encoding="unicode")


@dataclasses.dataclass(frozen=True)
class PhysicsOptions:
    """Tunables of `Physics`.

    Attributes:
        timestep_s: physics time step, s.
        kp: position gain per unit joint inertia, 1/s^2 (natural frequency squared).
        kv: velocity gain per unit joint inertia, 1/s (2 * damping ratio * natural frequency).
        gravity_compensation: feed qfrc_bias (gravity, Coriolis) and M(q) qddot_set
            forward into every actuator; False: the bare PD.
        payload_link: link that `attach_payload` loads; "" picks ``flange`` or
            ``tool0`` when the URDF has one, else the child link of the last
            actuated joint.
    """

    timestep_s: float = 0.001
    kp: float = 10000.0
    kv: float = 200.0
    gravity_compensation: bool = True
    payload_link: str = ""


class Physics:
    """The robot of one URDF in MuJoCo, commanded per actuated joint.

    Args:
        urdf: path of the URDF file.
        options: tunables; None means the defaults.
    """

    def __init__(self, urdf: str | Path, options: PhysicsOptions | None = None) -> None:
        self.options = options or PhysicsOptions()
        self.urdf_path = Path(urdf)
        text = self.urdf_path.read_text()
        all_joints = read_urdf_joints(text)
        self.joints: tuple[JointInfo, ...] = tuple(j for j in all_joints if j.mimic is None)
        self.mimic_joints: tuple[JointInfo, ...] = tuple(j for j in all_joints if j.mimic is not None)
        if not self.joints:
            raise ValueError(f"{self.urdf_path} has no movable joint")
        self.joint_names: tuple[str, ...] = tuple(j.name for j in self.joints)
        self.link_names: tuple[str, ...] = tuple(link.get("name", "") for link in ET.fromstring(text).iter("link"))

        spec = mujoco.MjSpec.from_string(strip_meshes(text))
        spec.compiler.fusestatic = False  # keep every link a body (push, payload by link name)
        spec.compiler.discardvisual = True
        spec.option.timestep = self.options.timestep_s
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.gravity = [0.0, 0.0, -9.81]
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        for equality in spec.equalities:  # mimic joints: stiff coupling (time constant 4 ms)
            equality.solref = [4.0 * self.options.timestep_s, 1.0]
        self.payload_link = self._payload_link(all_joints)
        flange = spec.body(self.payload_link)
        if flange is None:
            raise ValueError(f"payload link '{self.payload_link}' is not a link of {self.urdf_path}")
        payload = flange.add_body(name=PAYLOAD_BODY)
        payload.mass = 0.0
        payload.inertia = [0.0, 0.0, 0.0]
        payload.explicitinertial = True
        for joint in self.joints:
            actuator = spec.add_actuator(name=joint.name, target=joint.name)
            actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
            actuator.set_to_position(kp=1.0, kv=0.0)  # gains set per joint after the first compile
            actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        self.spec = spec
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model

        self._qpos = np.array([m.jnt_qposadr[m.joint(n).id] for n in self.joint_names])
        self._dof = np.array([m.jnt_dofadr[m.joint(n).id] for n in self.joint_names])
        self._actuator = np.array([m.actuator(n).id for n in self.joint_names])
        index = {n: i for i, n in enumerate(self.joint_names)}
        # mimic joints whose source is actuated: (mimic joint id, source index, multiplier, offset)
        driven = [
            (m.joint(j.name).id, index[j.mimic[0]], j.mimic[1], j.mimic[2])
            for j in self.mimic_joints
            if j.mimic is not None and j.mimic[0] in index
        ]
        inertia = m.dof_M0[self._dof].copy()
        for joint_id, source, multiplier, _ in driven:  # a joint drives its mimic joints too
            inertia[source] += multiplier**2 * m.dof_M0[m.jnt_dofadr[joint_id]]
        self.kp = self.options.kp * inertia
        self.kv = self.options.kv * inertia
        m.actuator_gainprm[self._actuator, 0] = self.kp
        m.actuator_biasprm[self._actuator, 0] = 0.0
        m.actuator_biasprm[self._actuator, 1] = -self.kp
        m.actuator_biasprm[self._actuator, 2] = -self.kv
        # (mimic dof, source index, multiplier) and (mimic qpos address, source index, multiplier, offset)
        self._mimic = [(m.jnt_dofadr[joint_id], source, multiplier) for joint_id, source, multiplier, _ in driven]
        self._mimic_qpos = [
            (m.jnt_qposadr[joint_id], source, multiplier, offset) for joint_id, source, multiplier, offset in driven
        ]

        self.lower = np.array([j.lower for j in self.joints])
        self.upper = np.array([j.upper for j in self.joints])
        self.velocity_limit = np.array([j.velocity for j in self.joints])
        self._payload_body = m.body(PAYLOAD_BODY).id
        self._scratch = mujoco.MjData(m)
        self._target = np.zeros(len(self.joints))
        self._target_velocity = np.zeros(len(self.joints))
        self._target_acceleration = np.zeros(len(self.joints))
        self._acceleration_nv = np.zeros(m.nv)
        self._inertial_nv = np.zeros(m.nv)
        self._frozen: dict[int, float] = {}
        self._pushes: dict[int, tuple[np.ndarray, float]] = {}  # body id -> (force N, end time s)
        self.payload: tuple[float, tuple[float, float, float]] = (0.0, (0.0, 0.0, 0.0))
        self.reset(np.clip(np.zeros(len(self.joints)), self.lower, self.upper))

    # ------------------------------------------------------------------ state
    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    @property
    def q(self) -> np.ndarray:
        """Joint positions, rad (m), a copy."""
        return self.data.qpos[self._qpos].copy()

    @property
    def qdot(self) -> np.ndarray:
        """Joint velocities, rad/s (m/s), a copy."""
        return self.data.qvel[self._dof].copy()

    @property
    def torque(self) -> np.ndarray:
        """Actuator torques of the last step, N m (N), a copy."""
        return self.data.actuator_force[self._actuator].copy()

    @property
    def frozen(self) -> tuple[str, ...]:
        return tuple(self.joint_names[i] for i in sorted(self._frozen))

    def joint_index(self, name: str) -> int:
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ValueError(f"no actuated joint '{name}'; joints: {', '.join(self.joint_names)}") from None

    # --------------------------------------------------------------- commands
    def reset(self, position: npt.ArrayLike) -> None:
        """Put the robot at rest at `position` (rad), commanded to stay there; faults stay."""
        q = np.asarray(position, dtype=float)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qpos] = q
        for address, source, multiplier, offset in self._mimic_qpos:
            self.data.qpos[address] = offset + multiplier * q[source]
        mujoco.mj_forward(self.model, self.data)
        self.set_command(q)
        for index in self._frozen:
            self._frozen[index] = float(q[index])

    def set_command(
        self,
        position: npt.ArrayLike,
        velocity: npt.ArrayLike | None = None,
        acceleration: npt.ArrayLike | None = None,
    ) -> None:
        """Set-point (rad), its velocity (rad/s) and acceleration (rad/s^2) per actuated joint, held until changed."""
        self._target[:] = position
        self._target_velocity[:] = 0.0 if velocity is None else velocity
        self._target_acceleration[:] = 0.0 if acceleration is None else acceleration

    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps with the current command."""
        m, d = self.model, self.data
        for _ in range(n):
            mujoco.mj_step1(m, d)  # positions and velocities: qfrc_bias of this state
            target, velocity, acceleration = self._target, self._target_velocity, self._target_acceleration
            if self._frozen:
                target, velocity, acceleration = target.copy(), velocity.copy(), acceleration.copy()
                for index, held in self._frozen.items():
                    target[index], velocity[index], acceleration[index] = held, 0.0, 0.0
            ctrl = target + (self.kv / self.kp) * velocity
            if self.options.gravity_compensation:
                force = d.qfrc_bias.copy()
                if acceleration.any():  # the method: np.any costs ~10x as much per call
                    self._acceleration_nv[self._dof] = acceleration
                    for dof, source, multiplier in self._mimic:
                        self._acceleration_nv[dof] = multiplier * acceleration[source]
                    mujoco.mj_mulM(m, d, self._inertial_nv, self._acceleration_nv)
                    force += self._inertial_nv
                feed_forward = force[self._dof]
                for dof, source, multiplier in self._mimic:
                    feed_forward[source] += multiplier * force[dof]
                ctrl += feed_forward / self.kp
            d.ctrl[self._actuator] = ctrl
            self._apply_pushes()
            mujoco.mj_step2(m, d)

    def push(self, link: str, force_world_n: npt.ArrayLike, duration_s: float) -> None:
        """Apply `force_world_n` (N, world frame, at the link's centre of mass) for `duration_s`."""
        force = np.asarray(force_world_n, dtype=float)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise ValueError("a push needs 3 finite force values (N, world frame)")
        if duration_s <= 0.0:
            raise ValueError("a push needs a duration > 0 s")
        self._pushes[self._body(link)] = (force, self.time_s + duration_s)

    def freeze(self, joint: str, frozen: bool = True) -> None:
        """Hold `joint` where it is now (it stops following its set-point), or release it."""
        index = self.joint_index(joint)
        if frozen:
            self._frozen[index] = float(self.data.qpos[self._qpos[index]])
        else:
            self._frozen.pop(index, None)

    def attach_payload(self, mass_kg: float, offset_m: npt.ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Load the payload link with `mass_kg` at `offset_m` (its frame); 0 kg removes the payload."""
        offset = np.asarray(offset_m, dtype=float)
        if offset.shape != (3,) or not np.all(np.isfinite(offset)):
            raise ValueError("a payload offset needs 3 finite values (m, flange frame)")
        if not math.isfinite(mass_kg) or mass_kg < 0.0:
            raise ValueError("a payload mass must be >= 0 kg")
        body = self._payload_body
        self.model.body_mass[body] = mass_kg
        self.model.body_ipos[body] = offset
        self.model.body_inertia[body] = [0.4 * mass_kg * _PAYLOAD_RADIUS_M**2] * 3
        mujoco.mj_setConst(self.model, self._scratch)  # subtree masses etc.; scratch data keeps the state
        self.payload = (float(mass_kg), (float(offset[0]), float(offset[1]), float(offset[2])))

    def clear_faults(self) -> None:
        """Release every frozen joint, end every push, remove the payload."""
        self._frozen.clear()
        self._pushes.clear()
        self.data.xfrc_applied[:] = 0.0
        if self.payload[0] > 0.0:
            self.attach_payload(0.0)

    # -------------------------------------------------------------- internals
    def _apply_pushes(self) -> None:
        if not self._pushes:
            return
        now = self.time_s
        self.data.xfrc_applied[:] = 0.0
        for body, (force, end) in list(self._pushes.items()):
            if now >= end:
                del self._pushes[body]
            else:
                self.data.xfrc_applied[body, :3] += force

    def _body(self, link: str) -> int:
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, link)
        if body <= 0:
            raise ValueError(f"no link '{link}' that can move; links: {', '.join(self.link_names)}")
        return body

    def _payload_link(self, joints: list[JointInfo]) -> str:
        if self.options.payload_link:
            return self.options.payload_link
        for name in ("flange", "tool0"):
            if name in self.link_names:
                return name
        return [j for j in joints if j.mimic is None][-1].child
