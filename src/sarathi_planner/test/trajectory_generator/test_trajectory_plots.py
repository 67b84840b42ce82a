"""The trajectory plots: one PNG per generator and a comparison, and an execution against its plan, each a
valid PNG of the promised size."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from sarathi_core import plots
from sarathi_core.framework.errors import SarathiError
from sarathi_planner.trajectory_generator import reference
from sarathi_planner.trajectory_generator.spline_scaling import SplineScaling
from sarathi_planner.trajectory_generator.time_optimal import Toppra
from sarathi_robot_kuka.description import ACTIVE_JOINTS
from trajectory_testing import arm_limits, make, smooth_path

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_write_plots_writes_a_png_per_generator_and_a_comparison_at_1200_by_1000(tmp_path):
    limits = arm_limits()
    waypoints = smooth_path(3, points=5, limits=limits)
    generators = {"toppra": make(Toppra), "spline_scaling": make(SplineScaling, jerk_ratio=5.0)}
    trajectories = {name: g.generate(waypoints, limits, plots.PLOT_PERIOD_S) for name, g in generators.items()}
    jerk = {name: reference.jerk_limits(g, limits) for name, g in generators.items()}
    assert jerk["toppra"] is None and np.allclose(jerk["spline_scaling"], 5.0 * limits.acceleration)

    written = plots.write_plots(trajectories, limits, ACTIVE_JOINTS, tmp_path / "out", jerk, note="5 points")

    assert [p.name for p in written] == [
        "trajectory_toppra.png",
        "trajectory_spline_scaling.png",
        "trajectory_comparison.png",
    ]
    for path in written:
        assert path.read_bytes()[:8] == PNG_SIGNATURE
        with Image.open(path) as image:
            assert image.format == "PNG" and image.size == (plots.WIDTH_PX, plots.HEIGHT_PX) == (1200, 1000)
            image.verify()
        assert path.stat().st_size < 200_000


def test_write_plots_refuses_names_that_do_not_match_the_joints(tmp_path):
    limits = arm_limits()
    trajectory = make(Toppra).generate(smooth_path(3, points=3, limits=limits), limits)
    with pytest.raises(SarathiError, match="joint names") as error:
        plots.write_plots({"toppra": trajectory}, limits, ["a1", "a2"], tmp_path)
    assert error.value.hint
    with pytest.raises(SarathiError, match="no trajectory"):
        plots.write_plots({}, limits, ACTIVE_JOINTS, tmp_path)
    assert not list(tmp_path.iterdir())


def assert_png(path):
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    with Image.open(path) as image:
        assert image.format == "PNG" and image.size == (plots.WIDTH_PX, plots.HEIGHT_PX)
        image.verify()


def test_write_plots_without_the_comparison_writes_one_png_per_generator(tmp_path):
    limits = arm_limits()
    trajectory = make(Toppra).generate(smooth_path(4, points=4, limits=limits), limits, plots.PLOT_PERIOD_S)
    written = plots.write_plots({"toppra": trajectory}, limits, ACTIVE_JOINTS, tmp_path, comparison=False)
    assert [p.name for p in written] == ["trajectory_toppra.png"] and sorted(tmp_path.iterdir()) == written
    assert_png(written[0])


def test_write_execution_plot_draws_the_executed_motion_over_the_plan(tmp_path):
    limits = arm_limits()
    planned = make(Toppra).generate(smooth_path(5, points=4, limits=limits), limits, 0.004)
    rng = np.random.default_rng(5)
    times = np.arange(-0.2, planned.duration + 0.5, 0.004)  # recorded a little before and after
    executed = np.stack(
        [np.interp(times - 0.03, planned.times, planned.positions[:, j]) for j in range(6)], axis=1
    ) + rng.normal(0.0, 1e-4, (times.size, 6))

    path = plots.write_execution_plot(
        planned, times, executed, ACTIVE_JOINTS, tmp_path / "run" / "execution.png", note="executed by a test"
    )

    assert path == tmp_path / "run" / "execution.png"
    assert_png(path)
    assert path.stat().st_size < 300_000


def test_write_execution_plot_refuses_what_it_cannot_draw(tmp_path):
    limits = arm_limits()
    planned = make(Toppra).generate(smooth_path(6, points=3, limits=limits), limits)
    with pytest.raises(SarathiError, match="no executed motion") as error:
        plots.write_execution_plot(planned, np.zeros(0), np.zeros((0, 6)), ACTIVE_JOINTS, tmp_path / "a.png")
    assert error.value.hint
    with pytest.raises(SarathiError, match="6 joint names") as error:
        plots.write_execution_plot(planned, np.zeros(3), np.zeros((3, 5)), ACTIVE_JOINTS, tmp_path / "a.png")
    assert error.value.hint
    assert not list(tmp_path.iterdir())
