"""Plugin discovery and loading, with distributions written to a temporary site dir."""

import pytest

from plugin_dists import make_distribution
from sarathi_core.estimator.interface import EstimatorPlugin
from sarathi_core.framework.errors import ErrorCode, PluginError
from sarathi_core.framework.plugins import check_group, discover, load_plugin_class

GROUP = "sarathi.test_fake_estimators"


class FakeInterface(EstimatorPlugin):
    GROUP = GROUP


GOOD = """
from sarathi_core.estimator.interface import EstimatorPlugin
class Good(EstimatorPlugin):
    interface_version = 1
    def update(self, sample):
        return sample
"""


def test_discovers_and_loads_a_registered_plugin(site):
    make_distribution(site, "goodpkg", GROUP, {"good": GOOD})
    assert "good" in discover(GROUP)
    cls, info = load_plugin_class(GROUP, "good", EstimatorPlugin)
    assert cls.__name__ == "Good" and info.distribution == "goodpkg" and info.version == "1.0"


def test_unknown_plugin_lists_the_available_ones(site):
    make_distribution(site, "goodpkg", GROUP, {"good": GOOD})
    with pytest.raises(PluginError) as caught:
        load_plugin_class(GROUP, "nosuch", EstimatorPlugin)
    assert caught.value.code == ErrorCode.UNKNOWN_PLUGIN
    assert "available: good" in caught.value.message
    assert "good" in caught.value.hint


def test_a_distribution_installed_after_start_is_found(site):
    assert "late" not in discover(GROUP)
    make_distribution(site, "latepkg", GROUP, {"late": GOOD.replace("Good", "Late")})
    cls, _ = load_plugin_class(GROUP, "late", EstimatorPlugin)
    assert cls.__name__ == "Late"


def test_broken_plugins_are_reported_with_the_reason_and_the_working_ones(site):
    make_distribution(
        site,
        "mixed",
        GROUP,
        {
            "good": GOOD,
            "crashes": "raise RuntimeError('boom at import')\n",
        },
    )
    # both entries live in one module, so one broken plugin breaks that module: use two dists
    make_distribution(site, "fine", GROUP, {"fine": GOOD.replace("Good", "Fine")})
    working, broken = check_group(GROUP, EstimatorPlugin)
    assert working == ["fine"]
    assert "boom at import" in broken["crashes"] and "boom at import" in broken["good"]
    with pytest.raises(PluginError) as caught:
        load_plugin_class(GROUP, "crashes", EstimatorPlugin)
    assert caught.value.code == ErrorCode.PLUGIN_LOAD_FAILED
    assert "fine" in caught.value.hint


def test_wrong_interface_version_is_refused(site):
    make_distribution(
        site,
        "oldpkg",
        GROUP,
        {"old": GOOD.replace("Good", "Old").replace("interface_version = 1", "interface_version = 0")},
    )
    with pytest.raises(PluginError, match="version 0.*provides version 1"):
        load_plugin_class(GROUP, "old", EstimatorPlugin)


def test_a_class_of_another_interface_is_refused(site):
    make_distribution(site, "otherpkg", GROUP, {"other": "class Other:\n    interface_version = 1\n"})
    with pytest.raises(PluginError, match="is not a EstimatorPlugin"):
        load_plugin_class(GROUP, "other", EstimatorPlugin)


def test_missing_methods_are_named(site):
    make_distribution(
        site,
        "halfpkg",
        GROUP,
        {
            "half": """
from sarathi_core.estimator.interface import EstimatorPlugin
class Half(EstimatorPlugin):
    interface_version = 1
"""
        },
    )
    with pytest.raises(PluginError, match="does not implement: update"):
        load_plugin_class(GROUP, "half", EstimatorPlugin)
