"""The sequencer's decisions on tracking errors, and the rest of a motion for re-checks."""

import numpy as np

from sarathi_control.sequencer.monitor import Action, MonitorSettings, TrackingMonitor, remaining_path, still_running


def feed(monitor, errors, dt=0.02, goal="g"):
    return [monitor.update(goal, k * dt, e, "a1") for k, e in enumerate(errors)]


def test_abort_on_the_first_violation_names_the_joint_and_the_tolerance():
    decisions = feed(TrackingMonitor(MonitorSettings(path_tolerance=0.05)), [0.01, 0.04, 0.06, 0.2])
    actions = [d.action for d in decisions]
    assert actions == [Action.NONE, Action.NONE, Action.ABORT, Action.NONE]  # once, then quiet
    assert "0.0600 rad (a1) > path_tolerance 0.05" in decisions[2].reason


def test_slow_then_resume_once_the_error_stayed_low():
    monitor = TrackingMonitor(
        MonitorSettings(path_tolerance=0.05, violation_action="slow", slow_factor=0.3, recover_time_s=0.1)
    )
    decisions = feed(monitor, [0.06, 0.07, 0.03, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02])
    assert decisions[0].action is Action.SLOW and decisions[0].speed_factor == 0.3
    resumed = [k for k, d in enumerate(decisions) if d.action is Action.RESUME]
    assert resumed == [8] and decisions[8].speed_factor == 1.0  # 0.02 from k=3 on: 0.1 s later


def test_pause_aborts_when_the_robot_does_not_catch_up():
    monitor = TrackingMonitor(MonitorSettings(path_tolerance=0.05, violation_action="pause", pause_timeout_s=0.5))
    decisions = feed(monitor, [0.06] * 40)
    assert decisions[0].action is Action.PAUSE and decisions[0].speed_factor == 0.0
    aborts = [k for k, d in enumerate(decisions) if d.action is Action.ABORT]
    assert aborts == [26] and "paused 0.5 s" in decisions[26].reason


def test_far_off_or_nan_aborts_whatever_the_action_and_a_new_goal_starts_afresh():
    monitor = TrackingMonitor(MonitorSettings(path_tolerance=0.05, violation_action="slow"))
    assert feed(monitor, [0.2])[0].action is Action.ABORT
    assert feed(monitor, [float("nan")], goal="h")[0].action is Action.ABORT
    assert feed(monitor, [0.01, 0.06], goal="i")[1].action is Action.SLOW
    replan = TrackingMonitor(MonitorSettings(path_tolerance=0.05, violation_action="replan"))
    assert feed(replan, [0.06])[0].action is Action.REPLAN


def test_the_rest_of_a_timed_trajectory_and_of_a_path():
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
    rest = remaining_path(points, np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.9, 0.0]), 1.5)
    assert np.allclose(rest, [[0.9, 0.0], [1.0, 1.0], [2.0, 1.0]])
    rest = remaining_path(points, None, np.array([1.0, 0.4]), 0.0)  # on the second edge
    assert np.allclose(rest, [[1.0, 0.4], [1.0, 1.0], [2.0, 1.0]])
    rest = remaining_path(points, None, np.array([2.0, 1.0]), 0.0)  # at the end
    assert np.allclose(rest, [[2.0, 1.0], [2.0, 1.0]])


def test_a_motion_runs_until_its_end_while_its_samples_come_or_its_controller_is_busy_with_it():
    assert still_running(0.4, age_s=0.1, goal_id="ab12", executing_goal="")
    assert not still_running(1.0, age_s=0.1, goal_id="ab12", executing_goal="ab12")  # it has arrived
    assert not still_running(0.4, age_s=2.0, goal_id="ab12", executing_goal="")  # stopped, e.g. cancelled
    assert still_running(0.4, age_s=2.0, goal_id="ab12", executing_goal="ab12")  # the sequencer lags behind
    assert not still_running(0.4, age_s=2.0, goal_id="ab12", executing_goal="cd34")  # another goal now
