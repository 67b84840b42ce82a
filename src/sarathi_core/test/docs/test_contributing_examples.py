"""The worked examples of docs/contributing.md work: each block marked ``<!-- example: NAME in GROUP -->``
becomes a throw-away plugin distribution, is loaded through the plugin loader and used on a small
problem (a planner plans, a controller steps an ideal robot to the end, a robot moves)."""

from __future__ import annotations

import logging
import pathlib
import re
import time

import numpy as np
import pytest

from plugin_dists import make_distribution
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.framework.plugins import PluginContext, configured_plugin, load_plugin_class

DOC = pathlib.Path(__file__).resolve().parents[4] / "docs" / "contributing.md"
MARKED = re.compile(r"<!-- example: (\w+) in ([\w.]+) -->\n```python\n(.*?)```", re.DOTALL)


def examples() -> dict[str, tuple[str, str]]:
    """name -> (entry-point group, source) of every marked block."""
    return {name: (group, source) for name, group, source in MARKED.findall(DOC.read_text())}


def install(site: pathlib.Path, name: str) -> str:
    """Install the example `name` as distribution ``doc_<name>``; returns its group."""
    group, source = examples()[name]
    make_distribution(site, f"doc_{name}", group, {name: source})
    return group


def test_the_page_marks_a_planner_a_controller_and_a_robot():
    groups = {group for group, _ in examples().values()}
    assert groups == {"sarathi.planners", "sarathi.controllers", "sarathi.robots"}, examples().keys()


class Box2D:
    """Validity of a 2-joint problem: the square [0.4, 0.6]^2 is an obstacle (straight lines probed finely)."""

    def is_valid(self, q: np.ndarray) -> bool:
        return not bool(np.all((q >= 0.4) & (q <= 0.6)))

    def motion_valid(self, q_a: np.ndarray, q_b: np.ndarray) -> bool:
        return all(self.is_valid(q_a + t * (q_b - q_a)) for t in np.linspace(0.0, 1.0, 201))


def test_the_planner_example_plans_straight_lines_and_refuses_a_blocked_one(site):
    from sarathi_planner.path_planner.interface import PlannerPlugin, PlanningProblem

    cls, _ = load_plugin_class(install(site, "straight_line"), "straight_line", PlannerPlugin)
    planner = cls()
    planner.configure(PluginContext("path_planner", {}, site, logging.getLogger("test")))

    def problem(*key_points) -> PlanningProblem:
        return PlanningProblem(
            start=np.zeros(2),
            key_points=np.array(key_points, dtype=float),
            lower=-np.ones(2),
            upper=np.ones(2),
            validity=Box2D(),
            time_limit_s=1.0,
        )

    path = planner.plan(problem([0.0, 1.0], [1.0, 1.0]))  # around the square
    assert np.array_equal(path.waypoints, [[0, 0], [0, 1], [1, 1]]) and path.key_point_indices == (1, 2)
    with pytest.raises(SarathiError) as blocked:
        planner.plan(problem([1.0, 1.0]))  # through it
    assert blocked.value.code == ErrorCode.PLANNING_FAILED and "rrt_connect" in blocked.value.hint
    with pytest.raises(SarathiError) as inside:
        planner.plan(problem([0.5, 0.5]))
    assert inside.value.code == ErrorCode.GOAL_IN_COLLISION


def test_the_controller_example_steps_an_ideal_robot_along_the_path(site):
    from sarathi_control.motion_controller.interface import ControllerPlugin, ControlLimits, ControlStatus, RobotSample

    group = install(site, "waypoint_hopper")
    controller = configured_plugin(ControllerPlugin, "waypoint_hopper", "motion_controller")
    assert load_plugin_class(group, "waypoint_hopper", ControllerPlugin)[0].COMMAND_MODE == "ptp"
    path = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, 0.0], [0.3, 0.5, -0.2]])
    limits = ControlLimits(-np.ones(3), np.ones(3), np.full(3, 1.0), np.full(3, 2.0))
    assert controller.set_path(path, limits, 0.001) == 3
    q, sent, steps = path[0].copy(), [], 0
    while True:
        step = controller.update(RobotSample(q.copy(), np.zeros(0), 0.004 * steps))
        steps += 1
        if step.command is not None:  # the ideal robot: 10 % of the way each period
            sent.append(step.command.positions.copy())
        if sent:
            q += 0.1 * (sent[-1] - q) if np.max(np.abs(sent[-1] - q)) > 1e-4 else sent[-1] - q
        if step.status == ControlStatus.FINISHED or steps > 1000:
            break
    assert step.status == ControlStatus.FINISHED and step.progress == 1.0, steps
    assert np.allclose(sent, path[1:]) and np.allclose(q, path[-1], atol=0.001)


def test_the_robot_example_describes_a_ur5_and_moves_it(site):
    from sarathi_core.robot.interface import RobotPlugin

    install(site, "mock_ur5")
    robot = configured_plugin(RobotPlugin, "mock_ur5", "robot")
    try:
        description = robot.description()
        assert description.name == "ur5" and len(description.active_joints) == 6
        assert description.tip_link == "tool0" and description.passive_joints == ()
        robot.activate()
        target = np.array([0.5, -1.0, 1.2, -0.4, 0.6, 0.3])
        robot.goto_position(target, np.full(6, 3.0), np.full(6, 10.0))
        deadline = time.monotonic() + 5.0
        while robot.reading().moving and time.monotonic() < deadline:
            time.sleep(0.01)
        assert np.allclose(robot.reading().positions, target)
    finally:
        robot.shutdown()
