"""Parameter estimator node: the payload on a link from the joint torques (thesis 5.1.1).

Takes ``/sarathi/joint_states_slow`` (``/joint_states`` at 50 Hz: positions and the measured
motor torques in ``effort``) on the component's side node into a bounded window of
``window_s``, and the robot from ``/robot_description``. At ``publish_rate_hz`` it
estimates the payload from the window's samples at rest (see
`sarathi_core.parameter_estimator.payload`) and publishes it with its confidence as
``sarathi_msgs/PayloadEstimate`` on ``/sarathi/payload_estimate``; nothing is published
while there is no estimate (no robot, the robot moves, nothing observable).
``~/estimate_payload`` (std_srvs/Trigger) answers the current estimate as text, or why
there is none and what to do; ``~/reset`` forgets the window (after the payload changed).
Bad samples (NaN, missing efforts, another robot's joints) are dropped and counted, never fatal.
"""

from __future__ import annotations

import threading
import traceback

from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from sarathi_core.component import SLOW_JOINT_STATES_TOPIC, Component
from sarathi_core.framework.errors import NotReadyError, SarathiError
from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.parameter_estimator.payload import PayloadEstimate as Estimate
from sarathi_core.parameter_estimator.payload import PayloadModel, PayloadWindow, RejectedSample
from sarathi_core.ros.qos import LATCHED
from sarathi_msgs.msg import Event, PayloadEstimate

TOPIC = "/sarathi/payload_estimate"
_WINDOW_PARAMETERS = ("window_s", "min_samples", "rest_speed_rad_s", "rest_time_s")


class ParameterEstimator(Component):
    COMPONENT = "parameter_estimator"
    PARAMETERS = (
        ParameterSpec(
            "window_s",
            10.0,
            "Length of the window of joint states the payload is estimated "
            "from, s (only its samples at rest are used: make it span a few poses).",
            min_value=0.5,
            max_value=60.0,
        ),
        ParameterSpec(
            "payload_link",
            "",
            "Link that carries the payload; the centre of mass is given in its "
            "frame. Empty: 'flange' or 'tool0' if the robot has one, else the child link of its "
            "last joint (the simulator's attach_payload link).",
        ),
        ParameterSpec(
            "min_samples",
            25,
            "Fewest samples at rest in the window for an estimate (they come at 50 Hz: 25 are half a second).",
            min_value=1,
            max_value=60000,
        ),
        ParameterSpec(
            "rest_speed_rad_s",
            0.01,
            "A sample is at rest when no joint moves more than this "
            "speed times rest_time_s within rest_time_s before and after it, rad/s.",
            min_value=1e-4,
            max_value=1.0,
        ),
        ParameterSpec(
            "rest_time_s",
            0.1,
            "Time before and after a sample over which it must be at rest, s.",
            min_value=0.01,
            max_value=2.0,
        ),
        ParameterSpec(
            "publish_rate_hz", 1.0, "Rate of estimates on /sarathi/payload_estimate, Hz.", min_value=0.1, max_value=20.0
        ),
    )

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._lock = threading.Lock()  # the window: the input thread adds, the executor estimates
        self._urdf: str | None = None
        self._window: PayloadWindow | None = None
        self._model_error: SarathiError | None = None
        self._dropped_reported = 0
        self._publisher = None
        self._timer = None
        self.create_service(Trigger, "~/estimate_payload", self._estimate_payload)
        self.create_service(Trigger, "~/reset", self._reset)
        self.create_subscription(String, "/robot_description", self._on_description, LATCHED)
        # 50 Hz is plenty for poses held still, and a fifth of the CPU of /joint_states at 250 Hz
        self.fast_subscription(JointState, SLOW_JOINT_STATES_TOPIC, self._on_joint_state, 50)
        self.state.values.update(payload="no estimate yet")

    # -------------------------------------------------------------- lifecycle
    def on_configure_component(self) -> None:
        self._publisher = self.create_lifecycle_publisher(PayloadEstimate, TOPIC, 10)
        self._start_timer()

    def on_cleanup_component(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        if self._publisher is not None:
            self.destroy_lifecycle_publisher(self._publisher)
            self._publisher = None

    def _start_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(1.0 / self.param("publish_rate_hz"), self._publish)

    def check_parameter(self, name: str, value) -> str | None:
        urdf = getattr(self, "_urdf", None)  # None while the base class declares the parameters
        if name == "payload_link" and urdf is not None:
            try:
                PayloadModel(urdf, value)
            except SarathiError as exc:
                return f"{exc.message} ({exc.hint})"
        return None

    def on_parameters_changed(self, changed: dict) -> None:
        if "publish_rate_hz" in changed and self._timer is not None:
            self._start_timer()
        if "payload_link" in changed:
            self._build()
        elif any(name in changed for name in _WINDOW_PARAMETERS):
            with self._lock:
                if self._window is not None:
                    self._configure_window(self._window)

    # ----------------------------------------------------------------- inputs
    def _on_description(self, msg: String) -> None:
        self._urdf = msg.data
        self._build()

    def _build(self) -> None:
        """The model and an empty window for the current description and payload_link."""
        if self._urdf is None:
            return
        try:
            window = PayloadWindow(PayloadModel(self._urdf, self.param("payload_link")))
        except SarathiError as exc:
            with self._lock:
                self._window, self._model_error = None, exc
            self.emit(Event.ERROR, "robot_description_rejected", exc.code, exc.message, exc.hint)
            return
        self._configure_window(window)
        with self._lock:
            self._window, self._model_error, self._dropped_reported = window, None, 0
        model = window.model
        self.state.values["robot"] = f"payload on {model.payload_link}, torques of {', '.join(model.torque_joints)}"

    def _configure_window(self, window: PayloadWindow) -> None:
        window.window_s, window.min_samples = self.param("window_s"), self.param("min_samples")
        window.rest_speed_rad_s, window.rest_time_s = self.param("rest_speed_rad_s"), self.param("rest_time_s")

    def _on_joint_state(self, msg: JointState) -> None:
        stamp = msg.header.stamp
        t_s = (
            stamp.sec + 1e-9 * stamp.nanosec
            if (stamp.sec or stamp.nanosec)
            else self.get_clock().now().nanoseconds * 1e-9
        )
        with self._lock:
            window = self._window
            if window is None or not self.is_active:
                return
            try:
                window.add(t_s, msg.name, msg.position, msg.effort)
            except RejectedSample as exc:
                self.get_logger().warning(f"sample dropped: {exc}", throttle_duration_sec=5.0)

    # ---------------------------------------------------------------- outputs
    def _current(self) -> tuple[Estimate, float, int]:
        """The estimate, the newest sample's stamp (s) and the samples dropped in all; raises why there is none."""
        with self._lock:
            window, error = self._window, self._model_error
            if window is None:
                raise error or NotReadyError(
                    "no robot yet (nothing on /robot_description)",
                    hint="start the robot component; it publishes /robot_description",
                )
            return window.estimate(), window.newest_s, sum(window.dropped.values())

    def _publish(self) -> None:
        if not self.is_active or self._publisher is None:
            return
        try:
            estimate, newest_s, dropped = self._current()
        except SarathiError as exc:
            self.state.values["payload"] = f"no estimate: {exc.message}"
            return
        except Exception:  # a bug must not stop the node
            self.get_logger().error(f"payload estimate raised:\n{traceback.format_exc()}", throttle_duration_sec=10.0)
            return
        msg = PayloadEstimate(
            link=estimate.link,
            mass=estimate.mass_kg,
            mass_std=estimate.mass_std_kg,
            com=estimate.com_m.tolist(),
            com_std=estimate.com_std_m.tolist(),
            com_observable=[bool(v) for v in estimate.com_observable],
            samples=estimate.samples,
            poses=estimate.poses,
            residual_rms=estimate.residual_rms_nm,
            samples_dropped=min(2**32 - 1, max(0, dropped - self._dropped_reported)),
        )
        self._dropped_reported = dropped
        msg.header.stamp.sec = int(newest_s)
        msg.header.stamp.nanosec = int(round((newest_s - int(newest_s)) * 1e9)) % 1_000_000_000
        msg.header.frame_id = estimate.link
        self._publisher.publish(msg)
        self.state.values["payload"] = estimate.describe()

    def _estimate_payload(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            self.require_active()
            estimate, _, dropped = self._current()
        except SarathiError as exc:
            response.success, response.message = False, str(exc)
            return response
        except Exception as exc:  # a bug must not stop the node
            self.get_logger().error(f"payload estimate raised:\n{traceback.format_exc()}")
            response.success, response.message = False, f"the estimate raised {type(exc).__name__}: {exc}"
            return response
        response.success = True
        response.message = estimate.describe() + (f"; {dropped} samples dropped" if dropped else "")
        return response

    def _reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            if self._window is not None:
                self._window.clear()
        response.success = True
        response.message = "the window is empty: the estimate starts afresh from the next samples at rest"
        return response


def main(args=None) -> int:
    from sarathi_core.bringup.runner import run

    return run([ParameterEstimator], args)
