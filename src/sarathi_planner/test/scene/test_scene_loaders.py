"""Choosing a scene loader: by format, extension or header; loaders as entry-point plugins."""

import pathlib
import subprocess
import sys
import textwrap

import pytest

from sarathi_core.framework.errors import ErrorCode
from sarathi_core.framework.plugins import load_plugin_class
from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.inventor import InventorLoader
from sarathi_planner.scene.loaders import SceneLoader, available_loaders, builtin_loaders, load_scene
from sarathi_planner.scene.yaml_format import YamlSceneLoader

IV = "#Inventor V2.0 ascii\nDEF o mpkObstacle { DEF __triangulate__ Sphere { radius 10 } }\n"
YAML = "obstacles:\n  - {id: o, sphere: {radius: 0.01}}\n"


def test_the_interface():
    assert SceneLoader.GROUP == "sarathi.scene_loaders" and SceneLoader.INTERFACE_VERSION == 1
    for cls in builtin_loaders().values():
        assert issubclass(cls, SceneLoader) and cls.interface_version == SceneLoader.INTERFACE_VERSION
        assert not cls.__abstractmethods__ and cls.extensions and cls.summary
    assert InventorLoader.extensions == (".iv",) and ".yaml" in YamlSceneLoader.extensions


def test_by_extension_header_and_format(tmp_path):
    (tmp_path / "a.iv").write_text(IV)
    (tmp_path / "a.yml").write_text(YAML)
    (tmp_path / "a.scene").write_text(IV)
    for path in (tmp_path / "a.iv", str(tmp_path / "a.yml"), tmp_path / "a.scene"):
        scene = load_scene(path)
        assert scene.obstacle("o").parts[0].shape.dimensions == pytest.approx((0.01,))
    assert load_scene(IV).obstacle("o") is not None
    assert load_scene(YAML).obstacle("o") is not None
    assert load_scene(IV, format="inventor").obstacle("o") is not None
    assert load_scene(YAML, format=".yaml").obstacle("o") is not None


def test_text_includes_start_at_base_dir(tmp_path):
    (tmp_path / "inc.iv").write_text("#Inventor V2.0 ascii\nCube {}\n")
    text = '#Inventor V2.0 ascii\nDEF o mpkObstacle { File { name "inc.iv" } }\n'
    assert load_scene(text, base_dir=tmp_path).obstacle("o") is not None


def test_the_extension_wins_over_the_header(tmp_path):
    (tmp_path / "odd.yaml").write_text(IV)
    with pytest.raises(SceneError, match="the scene must be a mapping"):
        load_scene(tmp_path / "odd.yaml")


def test_choice_errors(tmp_path):
    with pytest.raises(SceneError) as caught:
        load_scene(YAML, format="step")
    assert caught.value.code == ErrorCode.INVALID_SCENE and "inventor, yaml" in caught.value.hint
    with pytest.raises(SceneError, match="cannot tell the scene format"):
        load_scene("Separator { Cube {} }\n")
    with pytest.raises(SceneError, match="no scene file"):
        load_scene(tmp_path / "missing.iv")
    with pytest.raises(SceneError, match="no scene file"):
        load_scene("scenes/missing.yaml")
    (tmp_path / "empty.txt").write_text("\n")
    with pytest.raises(SceneError, match="empty file"):
        load_scene(tmp_path / "empty.txt")
    (tmp_path / "empty.iv").write_text("")
    with pytest.raises(SceneError, match="empty file") as caught:
        load_scene(tmp_path / "empty.iv")
    assert (caught.value.line, caught.value.column) == (1, 1)


def test_swapped_loaders():
    class Fake(SceneLoader):
        interface_version = 1
        extensions = (".fake",)

        @classmethod
        def sniff(cls, text):
            return text.startswith("FAKE")

        def load(self, text, source, base_dir):
            from sarathi_planner.scene.model import Scene

            return Scene(robot_file=text)

    assert load_scene("FAKE 1", loaders={"fake": Fake}).robot_file == "FAKE 1"
    with pytest.raises(SceneError, match="cannot tell"):
        load_scene(IV, loaders={"fake": Fake})


PLUGIN = """
from sarathi_planner.scene.loaders import SceneLoader
from sarathi_planner.scene.model import Scene


class Text(SceneLoader):
    interface_version = 1
    extensions = (".txt",)

    @classmethod
    def sniff(cls, text):
        return text.startswith("robot file:")

    def load(self, text, source, base_dir):
        return Scene(robot_file=text.split(":", 1)[1].strip())


class Old(Text):
    interface_version = 0
"""


def install_plugin(site: pathlib.Path) -> None:
    (site / "textscene_plugins.py").write_text(PLUGIN)
    info = site / "textscene-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: textscene\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[sarathi.scene_loaders]\ntext = textscene_plugins:Text\nold = textscene_plugins:Old\n"
    )


def test_an_installed_plugin_is_found_by_extension_and_header(tmp_path, monkeypatch):
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    install_plugin(site)
    loaders = available_loaders()
    assert {"inventor", "yaml", "text"} <= set(loaders) and "old" not in loaders  # wrong version left out
    cls, info = load_plugin_class(SceneLoader.GROUP, "text", SceneLoader)
    assert info.distribution == "textscene"
    (tmp_path / "r.txt").write_text("robot file: kr5.urdf")
    assert load_scene(tmp_path / "r.txt").robot_file == "kr5.urdf"
    assert load_scene("robot file: ur5.urdf\n").robot_file == "ur5.urdf"
    assert load_scene("robot file: x", format="text").robot_file == "x"


def test_the_scene_modules_never_import_rclpy():
    code = textwrap.dedent("""
        import sys
        import sarathi_planner.scene.loaders, sarathi_planner.scene.inventor
        import sarathi_planner.scene.yaml_format, sarathi_planner.scene.updates
        sarathi_planner.scene.loaders.load_scene("obstacles: []")
        assert "rclpy" not in sys.modules, "rclpy was imported"
    """)
    subprocess.run([sys.executable, "-c", code], check=True)
