"""The whole graph, started by the lifecycle manager and driven through the CLI."""

from __future__ import annotations

import signal
import time

import pytest

from sarathi_system import alive, cli

pytestmark = pytest.mark.system

SUBSET = """
name: subset
components:
  event_processor:
    parameters: {event_log_size: 500}
  path_planner:
  motion_controller:
"""


def test_a_subset_config_runs_exactly_the_listed_components(system):
    up = system(SUBSET)
    assert "3/3 components active" in up.output
    deadline = time.monotonic() + 10  # DDS discovery between new processes can take seconds
    while True:
        status = up.cli("status")
        assert status.returncode == 0, status.stderr
        lines = status.stdout.splitlines()[1:]
        if len(lines) >= 3 or time.monotonic() > deadline:
            break
    assert sorted(line.split()[0] for line in lines) == ["event_processor", "motion_controller", "path_planner"]
    assert all(line.split()[1] == "active" for line in lines), status.stdout
    assert "estimator" not in status.stdout
    assert up.cli("param", "get", "event_processor", "event_log_size").stdout.strip() == "500"


def test_parameters_via_the_cli_and_bad_input_gets_a_reason_and_a_hint(system):
    up = system(SUBSET)
    ok = up.cli("param", "set", "motion_controller", "position_tolerance", "0.01")
    assert ok.returncode == 0, ok.stderr
    assert up.cli("param", "get", "motion_controller", "position_tolerance").stdout.strip() == "0.01"

    too_big = up.cli("param", "set", "motion_controller", "position_tolerance", "5")
    assert too_big.returncode == 1 and "refused position_tolerance" in too_big.stderr
    assert "hint:" in too_big.stderr and "0.5" in too_big.stderr

    wrong_type = up.cli("param", "set", "event_processor", "event_log_size", "fast")
    assert wrong_type.returncode == 1 and "takes an integer" in wrong_type.stderr
    assert "whole number" in wrong_type.stderr

    unknown_name = up.cli("param", "get", "motion_controller", "speed")
    assert unknown_name.returncode == 1 and "motion_controller has no parameter 'speed'" in unknown_name.stderr
    assert "position_tolerance" in unknown_name.stderr

    unknown_node = up.cli("param", "list", "path_plannr")
    assert unknown_node.returncode == 1 and "no component 'path_plannr'" in unknown_node.stderr
    assert "path_planner" in unknown_node.stderr.split("hint:")[1]

    read_only = up.cli("param", "set", "motion_controller", "preferred_path_space", "cartesian")
    assert read_only.returncode == 1 and "read-only" in read_only.stderr

    unknown_plugin = up.cli("param", "set", "path_planner", "plugin", "nosuch")
    assert unknown_plugin.returncode == 1 and "no plugin 'nosuch'" in unknown_plugin.stderr
    assert "available:" in unknown_plugin.stderr and "rrt_connect" in unknown_plugin.stderr

    listing = up.cli("param", "list", "event_processor")
    assert listing.returncode == 0 and "event_log_size" in listing.stdout and "10 .. 100000" in listing.stdout

    # after all that, everything still runs
    for component in ("event_processor", "path_planner", "motion_controller"):
        assert " active " in up.cli("status", component).stdout


def test_lifecycle_transitions_via_the_cli(system):
    up = system(SUBSET)
    down = up.cli("lifecycle", "path_planner", "deactivate")
    assert down.returncode == 0 and "inactive" in down.stdout, down.stderr
    invalid = up.cli("lifecycle", "path_planner", "deactivate")
    assert invalid.returncode == 1 and "not possible" in invalid.stderr and "activate" in invalid.stderr
    assert up.cli("lifecycle", "path_planner", "activate").returncode == 0
    assert " active " in up.cli("status", "path_planner").stdout
    bad = up.cli("lifecycle", "path_planner", "explode")
    assert bad.returncode == 2 and "transitions:" in bad.stderr


def test_a_config_naming_a_missing_plugin_reports_it_and_runs_the_rest(system):
    up = system("""
components:
  event_processor:
  path_planner: {plugin: sbl9000}
  estimator:
""")
    assert "2/3 components active" in up.output
    assert "no plugin 'sbl9000'" in up.output and "rrt_connect" in up.output
    status = up.cli("status", "path_planner")
    assert "unconfigured" in status.stdout and "no plugin 'sbl9000'" in status.stdout
    assert " active " in up.cli("status", "estimator").stdout


def test_a_malformed_config_is_refused_before_anything_starts(tmp_path, env):
    config = tmp_path / "bad.yaml"
    config.write_text("components:\n  path_planner: {plugin: x}\n bad: indent\n")
    result = cli("up", "--config", str(config), env=env)
    assert result.returncode == 1
    assert "not valid YAML at line" in result.stderr and "hint:" in result.stderr
    missing = cli("up", "--config", str(tmp_path / "none.yaml"), env=env)
    assert missing.returncode == 1 and "cannot read the config file" in missing.stderr


def test_settings_are_remembered_across_a_restart(tmp_path, env, system):
    first = system(SUBSET)
    assert first.cli("param", "set", "path_planner", "planning_time", "2.5").returncode == 0
    first.stop()
    second = system(SUBSET)
    assert second.cli("param", "get", "path_planner", "planning_time").stdout.strip() == "2.5"


def test_shutdown_leaves_no_process_behind(system):
    up = system(SUBSET)
    assert len(up.children) == 3 and all(alive(pid) for pid in up.children)
    output = up.stop(signal.SIGTERM)
    assert up.process.returncode == 0, output
    deadline = time.monotonic() + 5
    while any(alive(pid) for pid in up.children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(alive(pid) for pid in up.children)
    assert "stopped every component" in output


def test_composed_mode_runs_every_component_in_one_process(system):
    up = system(SUBSET.replace("name: subset", "name: composed\ncompose: true"))
    assert "3/3 components active" in up.output
    assert len(up.children) == 1
