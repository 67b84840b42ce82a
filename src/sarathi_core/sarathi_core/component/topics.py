"""The names every component shares: its namespace, the status and event topics, and the
thinned joint-state streams (with `Thinned`, the rate limit that feeds them)."""

from __future__ import annotations

import time

NAMESPACE = "/sarathi"
EVENTS_TOPIC = "/sarathi/events"
STATUS_TOPIC = "/sarathi/component_status"
#: /joint_states and /sarathi/joint_estimate thinned to SLOW_RATE_HZ, for the components that need
#: the current state but not every sample (a 250 Hz subscription costs an rclpy process ~12 % of a core)
SLOW_JOINT_STATES_TOPIC = "/sarathi/joint_states_slow"
SLOW_ESTIMATE_TOPIC = "/sarathi/joint_estimate_slow"
SLOW_RATE_HZ = 50.0


class Thinned:
    """Passes a stream on at most every 1/`rate_hz` s (the first message at once)."""

    def __init__(self, rate_hz: float = SLOW_RATE_HZ) -> None:
        self._period_s, self._next_s = 1.0 / rate_hz, 0.0

    def due(self) -> bool:
        now = time.monotonic()
        if now < self._next_s:
            return False
        # keep the rate against jitter, but never burst after a pause
        self._next_s = max(self._next_s + self._period_s, now + 0.5 * self._period_s)
        return True
