"""``sarathi demo``'s run folder and the config it brings up to record into it (no ROS graph needed)."""

from __future__ import annotations

import datetime

import pytest

from sarathi_core.bringup.config import parse_config
from sarathi_core.cli.demo import recording_into, run_folder
from sarathi_core.framework.errors import ErrorCode, SarathiError

KNOWN = ["event_processor", "reporter", "robot"]
WHEN = datetime.datetime(2025, 6, 1, 14, 3, 27)


def test_the_run_folder_is_new_under_the_state_directory_or_the_one_given(tmp_path, monkeypatch):
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    first = run_folder(None, WHEN)
    assert first == tmp_path / "state" / "runs" / "demo-2025-06-01_14-03-27" and first.is_dir()
    assert run_folder(None, WHEN) == tmp_path / "state" / "runs" / "demo-2025-06-01_14-03-27_2"
    assert run_folder(str(tmp_path / "mine" / "run")) == tmp_path / "mine" / "run"
    assert (tmp_path / "mine" / "run").is_dir()


def test_a_run_folder_that_cannot_be_written_is_refused_with_a_hint(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(SarathiError, match="a_file is not a directory") as error:
        run_folder(str(blocker / "run"))
    assert "--out" in error.value.hint


def test_the_reporter_records_into_the_run_folder_once_the_demo_switches_it_on(tmp_path):
    config = parse_config("components:\n  robot:\n  reporter: {parameters: {record: true, rate_hz: 5.0}}\n", KNOWN)
    changed = recording_into(config, tmp_path / "run")
    assert changed.component("reporter").parameters == {
        "record": False,
        "rate_hz": 5.0,
        "bag_dir": str(tmp_path / "run"),
    }
    assert changed.component("robot") == config.component("robot")
    assert [c.name for c in changed.components] == [c.name for c in config.components]


def test_a_config_without_a_reporter_cannot_be_recorded(tmp_path):
    with pytest.raises(SarathiError, match="runs no reporter") as error:
        recording_into(parse_config("components: {robot: }", KNOWN), tmp_path)
    assert error.value.code == ErrorCode.NOT_AVAILABLE and "reporter:" in error.value.hint


def test_a_failure_is_one_line_with_a_hint():
    from sarathi_core.cli.demo import failed

    assert (
        failed("recording", SarathiError("no disk", hint="free some")) == "recording FAILED: no disk (hint: free some)"
    )
    assert failed("limits plot", OSError(28, "No space left on device")).startswith(
        "limits plot FAILED: [Errno 28] No space left on device (hint: "
    )
