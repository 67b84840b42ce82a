"""Finding a bag by name: `latest` looks in the bag folder and the demo's run folders, and says when there is none."""

from __future__ import annotations

import os
import time

import pytest

from sarathi_core.cli.bags import find_bag
from sarathi_core.framework.errors import ErrorCode, SarathiError


def fake_bag(folder):
    folder.mkdir(parents=True)
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    return folder


def test_latest_without_any_recording_is_an_error_with_a_hint(tmp_path, monkeypatch):
    monkeypatch.setenv("SARATHI_STATE_DIR", str(tmp_path / "state"))
    with pytest.raises(SarathiError) as caught:
        find_bag("latest")
    assert caught.value.code == ErrorCode.INVALID_REQUEST
    assert "nothing recorded yet" in caught.value.message and "./sarathi demo" in caught.value.hint


def test_latest_is_the_newest_of_the_bags_and_the_demo_runs(tmp_path, monkeypatch):
    state = tmp_path / "state"
    monkeypatch.setenv("SARATHI_STATE_DIR", str(state))
    recorded = fake_bag(state / "bags" / "20261224-100000")
    demo = fake_bag(state / "runs" / "demo-20261224_110000" / "bag")
    old = time.time() - 60
    os.utime(recorded / "metadata.yaml", (old, old))
    assert find_bag("latest") == demo
    os.utime(demo / "metadata.yaml", (old - 60, old - 60))
    assert find_bag("latest") == recorded
    assert find_bag("20261224-100000") == recorded
