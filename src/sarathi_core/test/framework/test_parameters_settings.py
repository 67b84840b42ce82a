import math

import yaml

from sarathi_core.framework.parameters import ParameterSpec
from sarathi_core.framework.settings import SettingsStore

TOL = ParameterSpec("position_tolerance", 0.01, "Tolerance, rad.", min_value=1e-4, max_value=0.5)


def test_range_is_checked_with_a_reason():
    assert TOL.check(0.1) is None
    assert "above its maximum 0.5" in TOL.check(0.9)
    assert "below its minimum" in TOL.check(0.0)


def test_type_nan_and_choices_are_checked():
    assert "takes a number" in TOL.check("fast")
    assert TOL.allowed == "from 0.0001 to 0.5"
    assert "finite" in TOL.check(math.nan)
    assert TOL.check(1 - 1) is not None  # int 0 coerces, then fails the range
    assert TOL.coerce(0) == 0.0 and isinstance(TOL.coerce(0), float)
    mode = ParameterSpec("mode", "abort", "What to do.", choices=("abort", "pause"))
    assert mode.check("pause") is None
    assert "not one of: abort, pause" in mode.check("explode")
    flag = ParameterSpec("simplify", True, "Simplify.")
    assert flag.check(1) is not None  # an int is not a bool
    count = ParameterSpec("n", 3, "Count.", min_value=0)
    assert count.check(True) is not None  # a bool is not an int


def test_settings_are_written_atomically_and_read_back(tmp_path):
    path = tmp_path / "settings" / "robot.yaml"
    store = SettingsStore(path)
    store.remember({"position_tolerance": 0.02, "plugin": "kuka"})
    assert yaml.safe_load(path.read_text()) == {"position_tolerance": 0.02, "plugin": "kuka"}
    assert SettingsStore(path).values == {"position_tolerance": 0.02, "plugin": "kuka"}
    store.forget(["plugin"])
    assert SettingsStore(path).values == {"position_tolerance": 0.02}
    store.forget()
    assert not path.exists()


def test_a_damaged_settings_file_is_set_aside_not_fatal(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_text("position_tolerance: [unclosed\n")
    store = SettingsStore(path)
    assert store.values == {}
    assert "unreadable" in store.load_error
    assert (tmp_path / "robot.yaml.damaged").exists()
