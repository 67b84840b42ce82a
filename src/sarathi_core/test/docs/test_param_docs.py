"""The parameter tables of docs/components/*.md are those the code declares (`./sarathi docs`)."""

import os
import pathlib

import pytest

from sarathi_core.docs import params
from sarathi_core.framework.parameters import ParameterSpec

DOCS = pathlib.Path(os.environ.get("SARATHI_ROOT", pathlib.Path(__file__).parents[4])) / "docs"


def _fixture_component(default: float = 0.5) -> params.ComponentParameters:
    return params.ComponentParameters(
        name="widget",
        target="pkg.widget.node:Widget",
        specs=(
            ParameterSpec("plugin", "fast", "Plugin of group 'sarathi.widgets'."),
            ParameterSpec("speed_m_s", default, "Speed, m/s.", min_value=0.0, max_value=2.0),
            ParameterSpec("port", 4711, "UDP port.", read_only=True),
        ),
        plugin_group="sarathi.widgets",
        plugins=(
            params.PluginParameters("fast", "pkg.fast:Fast", (ParameterSpec("gain", 1.0, "Gain | ratio."),)),
            params.PluginParameters("slow", "pkg.slow:Slow", (ParameterSpec("gain", 1.0, "Gain | ratio."),)),
            params.PluginParameters("bare", "pkg.bare:Bare", ()),
        ),
    )


def _page(tmp_path: pathlib.Path, body: str) -> pathlib.Path:
    page = tmp_path / "components" / "widget.md"
    page.parent.mkdir(parents=True)
    page.write_text(
        "# widget\n\nProse stays.\n\n<!-- params:begin widget -->\n" + body + "<!-- params:end -->\n\nMore prose.\n"
    )
    return page


def test_the_docs_show_the_parameters_the_code_declares():
    components = params.declared_parameters()
    assert components, "no component is registered under sarathi.components"
    staleness = params.stale_pages(DOCS, components)
    assert staleness.ok, (
        f"the parameter tables in {DOCS} differ from the code:\n{staleness.report()}\n"
        f"run '{params.FIX_COMMAND}' and commit the rewritten pages"
    )


def test_every_component_and_plugin_has_a_row_per_parameter():
    component = _fixture_component()
    block = params.render_block(component)
    assert "| `speed_m_s` | double | `0.5` | from 0 to 2 | yes | Speed, m/s. |" in block
    assert "| `port` | integer | `4711` |  | no (read-only) | UDP port. |" in block
    assert "Plugins `fast`, `slow` (group `sarathi.widgets`)" in block  # same specs: one table
    assert "Gain \\| ratio." in block  # a | does not split the cell
    assert "without parameters of their own: `bare`" in block


def test_a_stale_table_is_detected_and_rewritten(tmp_path):
    page = _page(tmp_path, params.render_block(_fixture_component(default=0.5)))
    current = {"widget": _fixture_component(default=0.5)}
    assert params.stale_pages(tmp_path, current).ok

    changed = {"widget": _fixture_component(default=0.7)}  # the code's default moved on
    staleness = params.stale_pages(tmp_path, changed)
    assert not staleness.ok
    assert staleness.pages == {page: ["widget"]}
    assert params.FIX_COMMAND in staleness.report() and str(page) in staleness.report()

    assert params.write_pages(tmp_path, changed) == [page]
    text = page.read_text()
    assert "`0.7`" in text and "`0.5`" not in text
    assert text.startswith("# widget\n\nProse stays.") and text.endswith("More prose.\n")
    assert params.stale_pages(tmp_path, changed).ok


def test_a_hand_edited_table_is_stale(tmp_path):
    body = params.render_block(_fixture_component()).replace("UDP port.", "The port.")
    _page(tmp_path, body)
    assert not params.stale_pages(tmp_path, {"widget": _fixture_component()}).ok


def test_a_component_without_a_table_is_reported_and_given_a_page(tmp_path):
    (tmp_path / "components").mkdir()
    staleness = params.stale_pages(tmp_path, {"widget": _fixture_component()})
    assert staleness.missing == ["widget"] and params.FIX_COMMAND in staleness.report()
    params.write_pages(tmp_path, {"widget": _fixture_component()})
    assert params.stale_pages(tmp_path, {"widget": _fixture_component()}).ok


def test_a_block_of_an_unknown_component_or_an_unclosed_marker_is_refused(tmp_path):
    with pytest.raises(params.SarathiError, match="not a registered component"):
        params.rewrite("<!-- params:begin gadget -->\n<!-- params:end -->\n", {"widget": _fixture_component()})
    with pytest.raises(params.SarathiError, match="has no"):
        params.rewrite("<!-- params:begin widget -->\n", {"widget": _fixture_component()})


def test_the_generator_imports_no_component_package_by_name():
    source = pathlib.Path(params.__file__).read_text()
    for package in ("sarathi_planner", "sarathi_control", "sarathi_robot_kuka", "sarathi_sim", "rclpy"):
        assert f"import {package}" not in source and f"from {package}" not in source
