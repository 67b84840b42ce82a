"""The viewer's pure parts: a URDF's visuals as meshes (a missing mesh as a placeholder box with a warning),
link poses by forward kinematics, the scene's obstacles, the side panel's text, and the page served on
loopback, refusing a port in use (viser alone would take the next one)."""

from __future__ import annotations

import math
import socket
import urllib.request

import numpy as np
import pytest

from sarathi_core.client import types as t
from sarathi_core.framework.errors import SarathiError
from sarathi_core.robot.kinematics import Kinematics
from sarathi_core.viewer import panel
from sarathi_core.viewer.page import PageOptions, ViewerPage, is_loopback
from sarathi_core.viewer.robot import LinkPoser, robot_visuals, transform, wxyz_of
from sarathi_core.viewer.scene import DISPLAY_ONLY_OPACITY, scene_meshes

URDF = """<robot name="two">
  <material name="orange"><color rgba="1 0.5 0 1"/></material>
  <link name="base"><visual><geometry><box size="0.2 0.2 0.1"/></geometry><material name="orange"/></visual></link>
  <link name="arm">
    <visual><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.5"/></geometry></visual>
    <visual><geometry><mesh filename="package://no_such_package/meshes/arm.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <link name="tcp"><visual><geometry><sphere radius="0.03"/></geometry>
    <material name="red"><color rgba="1 0 0 0.5"/></material></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="arm"/><child link="tcp"/><origin xyz="0.5 0 0"/></joint>
</robot>"""


def test_visuals_of_every_primitive_in_their_link_frames_with_materials():
    drawn = robot_visuals(URDF)
    kinds = [(v.link, v.kind) for v in drawn.visuals]
    assert kinds == [("base", "box"), ("arm", "cylinder"), ("arm", "placeholder"), ("tcp", "sphere")]
    base, cylinder, _, sphere = drawn.visuals
    assert base.rgb == (255, 128, 0) and base.opacity == 1.0
    assert np.allclose(base.vertices.min(axis=0), [-0.1, -0.1, -0.05])
    # the cylinder's axis (z) turned onto x by the origin's pitch, centred at x = 0.25
    assert np.allclose(cylinder.vertices.min(axis=0), [0.0, -0.05, -0.05], atol=1e-9)
    assert np.allclose(cylinder.vertices.max(axis=0), [0.5, 0.05, 0.05], atol=1e-9)
    assert sphere.rgb == (255, 0, 0) and sphere.opacity == 0.5
    assert drawn.links == ("base", "arm", "tcp")


def test_a_mesh_that_cannot_be_found_is_a_placeholder_box_with_a_warning():
    drawn = robot_visuals(URDF)
    placeholder = drawn.visuals[2]
    assert placeholder.source == "package://no_such_package/meshes/arm.stl"
    assert np.allclose(np.ptp(placeholder.vertices, axis=0), [0.1, 0.1, 0.1])  # 5 cm times the scale 2
    assert len(drawn.warnings) == 1
    assert "arm" in drawn.warnings[0] and "no_such_package" in drawn.warnings[0] and "placeholder" in drawn.warnings[0]


def test_a_mesh_file_is_loaded_relative_to_the_base_dir_and_a_broken_one_is_a_placeholder(tmp_path):
    import trimesh.creation

    trimesh.creation.box(extents=[1, 2, 3]).export(tmp_path / "part.stl")
    (tmp_path / "broken.stl").write_text("solid nothing here\n")
    urdf = """<robot name="m"><link name="a">
      <visual><geometry><mesh filename="part.stl" scale="0.1 0.1 0.1"/></geometry></visual>
      <visual><geometry><mesh filename="broken.stl"/></geometry></visual></link></robot>"""
    drawn = robot_visuals(urdf, base_dir=tmp_path)
    mesh, broken = drawn.visuals
    assert mesh.kind == "mesh" and np.allclose(np.ptp(mesh.vertices, axis=0), [0.1, 0.2, 0.3])
    assert broken.kind == "placeholder"
    assert len(drawn.warnings) == 1 and "broken.stl" in drawn.warnings[0] and "cannot be read" in drawn.warnings[0]


def test_a_bad_visual_is_left_out_with_a_warning_and_text_that_is_not_xml_is_refused():
    drawn = robot_visuals(
        '<robot name="x"><link name="a"><visual><geometry><box size="1 2"/></geometry></visual>'
        '</link><link name="b"><visual><geometry><sphere radius="0.1"/></geometry></visual></link></robot>'
    )
    assert [v.link for v in drawn.visuals] == ["b"]
    assert "link 'a' visual 0" in drawn.warnings[0]
    with pytest.raises(SarathiError, match="not valid XML"):
        robot_visuals("<robot")


def test_link_poses_follow_forward_kinematics():
    poser = LinkPoser(Kinematics(URDF), robot_visuals(URDF).links)
    poser.update(["j1", "unknown"], [math.pi / 2, 1.0])
    poses = poser.poses()
    assert np.allclose(poses["arm"][0], [0, 0, 0.1])
    assert np.allclose(poses["tcp"][0], [0, 0.5, 0.1], atol=1e-9)  # the arm turned a quarter about z
    w, x, y, z = poses["tcp"][1]
    assert np.allclose([w, x, y, z], [math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
    assert poser.values(["j1", "nope"]) == {"j1": pytest.approx(math.pi / 2)}


def test_quaternions_of_rotations_round_trip_against_rpy():
    rng = np.random.default_rng(3)
    for rpy in rng.uniform(-math.pi, math.pi, size=(50, 3)):
        matrix = transform((0, 0, 0), rpy)[:3, :3]
        w, x, y, z = wxyz_of(matrix)
        back = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        assert np.allclose(back, matrix, atol=1e-9)


def test_scene_obstacles_become_meshes_in_the_base_frame_display_only_translucent():
    crate = t.box("crate", [0.2, 0.2, 0.2], [1.0, 0.0, 0.1])
    pole = t.cylinder("pole", 0.05, 1.0, [0.0, 1.0, 0.5])
    shown = t.Obstacle("shown", pole.parts, visual_only=True)
    meshes = scene_meshes([crate, shown])
    assert [m.name for m in meshes] == ["crate", "shown"]
    assert np.allclose(meshes[0].vertices.mean(axis=0), [1.0, 0.0, 0.1])
    assert np.allclose(np.ptp(meshes[1].vertices, axis=0), [0.1, 0.1, 1.0], atol=1e-3)
    assert meshes[1].opacity == DISPLAY_ONLY_OPACITY and meshes[0].opacity > meshes[1].opacity


def test_panel_text_lists_components_with_errors_and_the_newest_events_first():
    text = panel.components_markdown(
        [
            panel.ComponentLine("robot", "active", "idle"),
            panel.ComponentLine("path_planner", "inactive", "error", error="NO_PATH: blocked", hint="move the box"),
        ]
    )
    lines = text.splitlines()
    assert lines[2].startswith("| path_planner") and "NO_PATH: blocked" in lines[2] and "move the box" in lines[2]
    log = panel.EventLog(2)
    for i in range(3):
        log.add(panel.EventLine(1.0e9 + i, "robot", "warn", f"kind_{i}", "TIMEOUT", "late | slow", "wait"))
    shown = log.markdown().splitlines()
    assert len(shown) == 2 and "kind_2" in shown[0] and "kind_1" in shown[1]
    assert "late / slow" in shown[0] and "hint: wait" in shown[0]


def test_the_page_serves_on_loopback_and_refuses_a_port_in_use():
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and not is_loopback("0.0.0.0")
    page = ViewerPage(PageOptions(port=0))
    try:
        url = page.start()
        assert url.startswith("http://127.0.0.1:")
        port = int(url.rsplit(":", 1)[1])
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200 and b"<html" in response.read().lower()
        with pytest.raises(OSError):  # bound on loopback only: another address of this host is not served
            other = socket.create_connection((_non_loopback_address(), port), timeout=2)
            other.close()
        taken = ViewerPage(PageOptions(port=port))
        with pytest.raises(SarathiError, match="in use") as raised:
            taken.start()
        assert "port" in raised.value.hint
        assert not taken.serving
    finally:
        page.stop()
    assert not page.serving


def _non_loopback_address() -> str:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("192.0.2.1", 9))  # no packet is sent: this only picks the outgoing interface
            address = probe.getsockname()[0]
        except OSError:
            address = ""
    if not address or address.startswith("127."):
        pytest.fail("this machine has no non-loopback address to check the bind against")
    return address
