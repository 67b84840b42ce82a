"""The default motion controller: the time-optimal motion along the certified edges, streamed.

The planned path's straight joint-space edges are what the path planner certified. This
controller times them with the time-optimal motion that keeps to them
(`edge_profile.EdgeTiming`: per edge a trapezoid of the path speed — with a jerk limit a
double-S — within every joint's limits at the request's scaling, at rest at each corner,
where a piecewise-linear path must come to rest), and streams it one set-point per control
period exactly as `trajectory_tracking` streams a trajectory: the same trajectory clock that
waits for a late robot (a time-scaling governor), the same speed factor for the sequencer's
slow / pause / resume, the same settling at the end and gripper check. Every set-point lies on
an edge, so the robot's path is the certified one; the speed along it is the fastest the
limits allow. See docs/components/motion_controller.md for why this, and not algorithm 1's
point-to-point feeding (`time_invariant`), is the default.
"""

from __future__ import annotations

import numpy as np

from sarathi_control.motion_controller.edge_profile import EdgeTiming
from sarathi_control.motion_controller.interface import ControlLimits
from sarathi_control.motion_controller.trajectory_tracking import TrajectoryTracking

#: the profile is sampled this often (and at every corner); the stream interpolates linearly between samples, s
SAMPLE_PERIOD_S = 0.002


class TimeOptimal(TrajectoryTracking):
    """Streams the time-optimal (optionally jerk-limited) motion along the path's straight edges."""

    INPUT = "path"
    summary = "streams the time-optimal motion along the certified edges (rest at corners, optional jerk limit)"

    def set_path(self, waypoints: np.ndarray, limits: ControlLimits, position_tolerance: float) -> int:
        self.timing = EdgeTiming(waypoints, limits.velocity, limits.acceleration, limits.jerk)
        return self.set_trajectory(self.timing.sampled(SAMPLE_PERIOD_S), limits, position_tolerance)
