"""Sarathi's YAML scene format: reading, units, meshes, strict validation, round trips."""

import math
import pathlib
import textwrap

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode
from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.loaders import load_scene
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape, ShapeKind
from sarathi_planner.scene.yaml_format import YamlSceneLoader, dump_yaml, pose_matrix, xyz_rpy

SCENES = pathlib.Path(__file__).resolve().parents[4] / "config" / "scenes"
TOL = 1e-9


def load(text, base_dir=pathlib.Path(".")):
    return YamlSceneLoader().load(textwrap.dedent(text), "s.yaml", base_dir)


def fails(text, line, column, words, base_dir=pathlib.Path(".")):
    with pytest.raises(SceneError) as caught:
        load(text, base_dir)
    error = caught.value
    assert error.code == ErrorCode.INVALID_SCENE
    assert (error.source, error.line, error.column) == ("s.yaml", line, column), str(error)
    assert words in error.message and error.hint
    return error


def write_box_stl(path, size=(1.0, 2.0, 3.0)):
    import trimesh

    trimesh.creation.box(extents=size).export(path)


def test_the_documented_example_loads(tmp_path):
    write_box_stl(tmp_path / "part.stl", (10.0, 20.0, 30.0))
    scene = load(
        """
        robot: {pose: {xyz: [-0.1, 0.085, 0.0], rpy: [0, 0, 0]}}
        obstacles:
          - id: table
            pose: {xyz: [0, 0, -0.005]}
            box: [1.2, 1.2, 0.01]
          - id: cyl
            pose: {xyz: [0.15, 0.15, 0.5], rpy: [1.5708, 0, 0]}
            cylinder: {radius: 0.12, height: 0.2}
          - id: part
            mesh: {file: part.stl, scale: 0.001}
            check_collision: true
        """,
        tmp_path,
    )
    assert np.allclose(scene.robot_pose[:3, 3], [-0.1, 0.085, 0.0])
    table, cyl, part = scene.obstacles
    assert table.parts[0].shape == Shape.box(1.2, 1.2, 0.01)
    assert np.allclose(table.parts[0].pose[:3, 3], [0, 0, -0.005])
    assert cyl.parts[0].shape == Shape.cylinder(0.12, 0.2)
    assert np.allclose(cyl.parts[0].pose[:3, 2], [0, -math.sin(1.5708), math.cos(1.5708)])  # lies along -y
    mesh = part.parts[0].shape
    assert mesh.kind is ShapeKind.MESH and len(mesh.triangles) == 12 and part.check_collision
    assert np.allclose(mesh.vertices.max(axis=0), [0.005, 0.01, 0.015])
    assert "s.yaml:10" in part.source


def test_parts_are_placed_relative_to_the_obstacle_pose():
    scene = load("""
        obstacles:
          - id: rack
            pose: {xyz: [1, 0, 0], rpy: [0, 0, 1.5707963267948966]}
            check_collision: false
            parts:
              - {pose: {xyz: [0.5, 0, 0]}, sphere: {radius: 0.1}}
              - {box: [0.1, 0.2, 0.3]}
        """)
    (rack,) = scene.obstacles
    assert not rack.check_collision
    assert np.allclose(rack.parts[0].pose[:3, 3], [1, 0.5, 0], atol=TOL)
    assert np.allclose(rack.parts[1].pose[:3, 3], [1, 0, 0], atol=TOL)
    assert rack.parts[0].shape == Shape.sphere(0.1)


def test_millimetres_and_inline_meshes():
    scene = load("""
        units: mm
        robot: {pose: {xyz: [-100, 85, 185]}, file: kuka.rob}
        obstacles:
          - {id: b, pose: {xyz: [150, 150, 60], rpy: [0, 0, 0.5]}, box: [120, 120, 120]}
          - {id: c, cylinder: {radius: 120, height: 200}}
          - id: m
            mesh: {vertices: [[0, 0, 0], [1000, 0, 0], [0, 1000, 0]], triangles: [[0, 1, 2]], scale: [1, 2, 1]}
        """)
    assert np.allclose(scene.robot_pose[:3, 3], [-0.1, 0.085, 0.185], atol=TOL)
    assert scene.robot_file == "kuka.rob"
    b, c, m = scene.obstacles
    assert np.allclose(b.parts[0].pose[:3, 3], [0.15, 0.15, 0.06], atol=TOL)
    assert np.allclose(b.parts[0].shape.dimensions, [0.12] * 3, atol=TOL)
    assert np.allclose(c.parts[0].shape.dimensions, [0.12, 0.2], atol=TOL)
    assert np.allclose(m.parts[0].shape.vertices, [[0, 0, 0], [1, 0, 0], [0, 2, 0]])


def test_an_empty_obstacle_list_and_no_robot():
    scene = load("obstacles: []\n")
    assert scene.obstacles == () and np.array_equal(scene.robot_pose, np.eye(4))


def test_rpy_is_urdf_fixed_axis_and_xyz_rpy_inverts_it():
    rng = np.random.default_rng(7)
    for _ in range(200):
        rpy = rng.uniform([-math.pi, -math.pi / 2, -math.pi], [math.pi, math.pi / 2, math.pi])
        pose = pose_matrix(rng.normal(size=3), rpy)
        xyz, back = xyz_rpy(pose)
        assert np.allclose(pose_matrix(xyz, back), pose, atol=TOL)
    roll, pitch, yaw = 0.3, 0.4, 0.5
    rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    assert np.allclose(pose_matrix((0, 0, 0), (roll, pitch, yaw))[:3, :3], rz @ ry @ rx)
    for gimbal in (math.pi / 2, -math.pi / 2):
        pose = pose_matrix((0, 0, 0), (0.7, gimbal, -0.2))
        assert np.allclose(pose_matrix(*xyz_rpy(pose)), pose, atol=TOL)


def random_scene(rng):
    obstacles = []
    for k in range(6):
        parts = []
        for _ in range(int(rng.integers(1, 4))):
            kind = rng.integers(4)
            if kind == 0:
                shape = Shape.box(*rng.uniform(0.01, 1, 3))
            elif kind == 1:
                shape = Shape.cylinder(*rng.uniform(0.01, 1, 2))
            elif kind == 2:
                shape = Shape.sphere(rng.uniform(0.01, 1))
            else:
                shape = Shape.mesh(rng.normal(size=(5, 3)), rng.integers(0, 5, size=(4, 3)))
            rpy = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi])
            parts.append(Part(shape, pose_matrix(rng.normal(size=3), rpy)))
        obstacles.append(Obstacle(f"o{k}", tuple(parts), bool(rng.integers(2))))
    return Scene(tuple(obstacles), pose_matrix(rng.normal(size=3), rng.uniform(-1, 1, 3)), "r.urdf")


def assert_same_scene(a, b):
    assert a.robot_file == b.robot_file
    assert np.allclose(a.robot_pose, b.robot_pose, rtol=0, atol=TOL)
    assert [(o.id, o.check_collision, len(o.parts)) for o in a.obstacles] == [
        (o.id, o.check_collision, len(o.parts)) for o in b.obstacles
    ]
    for x, y in zip(a.obstacles, b.obstacles):
        for p, q in zip(x.parts, y.parts):
            assert p.shape.kind is q.shape.kind
            assert np.allclose(p.shape.dimensions, q.shape.dimensions, rtol=0, atol=TOL)
            assert np.allclose(p.pose, q.pose, rtol=0, atol=TOL)
            if p.shape.kind is ShapeKind.MESH:
                assert np.allclose(p.shape.vertices, q.shape.vertices, rtol=0, atol=TOL)
                assert np.array_equal(p.shape.triangles, q.shape.triangles)


def test_round_trip_of_random_scenes():
    rng = np.random.default_rng(2024)
    for _ in range(5):
        scene = random_scene(rng)
        assert_same_scene(load(dump_yaml(scene)), scene)


@pytest.mark.parametrize("name", ["appendix_b.yaml", "cage.yaml", "shelf.yaml"])
def test_shipped_scenes_load_and_round_trip(name):
    scene = load_scene(SCENES / name)
    assert scene.obstacles
    assert_same_scene(load(dump_yaml(scene)), scene)


def test_shipped_cage_and_shelf_leave_room_for_the_arm():
    for name, clearance in (("cage.yaml", 0.95), ("shelf.yaml", 0.5)):
        scene = load_scene(SCENES / name)
        for obstacle in scene.obstacles:
            for part in obstacle.parts:
                assert np.linalg.norm(part.pose[:2, 3]) >= clearance, (name, obstacle.id)
    cage = load_scene(SCENES / "cage.yaml")
    bars = [p for o in cage.obstacles for p in o.parts if p.shape.kind is ShapeKind.CYLINDER]
    assert len(bars) == 28 and all(p.shape.dimensions[0] <= 0.01 for p in bars)


def test_dump_refuses_poses_that_are_not_rigid():
    scene = Scene((Obstacle("o", (Part(Shape.sphere(1), np.diag([2.0, 1, 1, 1])),)),))
    with pytest.raises(SceneError, match="not a rotation"):
        dump_yaml(scene)


# ---------------------------------------------------------------- errors with line and column


def test_unknown_keys():
    error = fails("obstacles:\n  - id: a\n    box: [1, 1, 1]\n    colour: red\n", 4, 5, "unknown key 'colour'")
    assert "check_collision" in error.hint
    fails("robots: {}\n", 1, 1, "unknown key 'robots'")
    fails(
        "obstacles:\n  - {id: a, pose: {xyz: [0, 0, 0], rot: [0, 0, 0]}, sphere: {radius: 1}}\n",
        2,
        36,
        "unknown key 'rot'",
    )


def test_wrong_types():
    fails("obstacles:\n  - id: a\n    box: [1, 'x', 1]\n", 3, 14, "must be a number")
    fails("obstacles:\n  - id: a\n    box: {x: 1}\n", 3, 10, "list of 3 numbers")
    fails("obstacles:\n  - id: a\n    box: [1, 1]\n", 3, 10, "list of 3 numbers, not 2 values")
    fails("obstacles:\n  - id: 12\n    box: [1, 1, 1]\n", 2, 9, "non-empty text")
    fails("obstacles:\n  - id: a\n    box: [1, 1, 1]\n    check_collision: 1\n", 4, 22, "true or false")
    fails("obstacles: {id: a}\n", 1, 12, "must be a list")
    fails("obstacles:\n  - id: a\n    sphere: {radius: true}\n", 3, 22, "must be a number")
    fails("- 1\n- 2\n", 1, 1, "must be a mapping")


def test_nan_infinity_and_non_positive_dimensions():
    fails("obstacles:\n  - id: a\n    pose: {xyz: [0, .nan, 0]}\n    box: [1, 1, 1]\n", 3, 21, "finite")
    fails("obstacles:\n  - id: a\n    sphere: {radius: .inf}\n", 3, 22, "finite")
    fails("obstacles:\n  - id: a\n    box: [1, -2, 1]\n", 3, 14, "greater than 0")
    fails("obstacles:\n  - id: a\n    cylinder: {radius: 0.1, height: 0}\n", 3, 37, "greater than 0")
    fails(
        "obstacles:\n  - id: a\n    mesh: {vertices: [[0, 0, 0]], triangles: [[0, 0, 0]], scale: -1}\n",
        3,
        66,
        "greater than 0",
    )


def test_duplicates():
    error = fails(
        "obstacles:\n  - {id: a, box: [1, 1, 1]}\n  - {id: b, box: [1, 1, 1]}\n  - {id: a, sphere: {radius: 1}}\n",
        4,
        10,
        "duplicate obstacle id 'a'",
    )
    assert "s.yaml:2:10" in error.message
    fails("obstacles:\n  - id: a\n    box: [1, 1, 1]\n    id: b\n", 4, 5, "duplicate key 'id'")


def test_shape_rules():
    fails("obstacles:\n  - id: a\n    box: [1, 1, 1]\n    sphere: {radius: 1}\n", 4, 5, "exactly one shape")
    fails("obstacles:\n  - id: a\n    pose: {xyz: [0, 0, 0]}\n", 2, 5, "exactly one shape, found 0")
    fails("obstacles:\n  - id: a\n    box: [1, 1, 1]\n    parts: [{box: [1, 1, 1]}]\n", 3, 5, "both 'parts' and 'box'")
    fails("obstacles:\n  - id: a\n    parts: []\n", 3, 12, "is empty")
    fails("obstacles:\n  - box: [1, 1, 1]\n", 2, 5, "has no 'id'")
    fails("obstacles:\n  - id: a\n    cylinder: {radius: 1}\n", 3, 15, "has no 'height'")
    fails(
        "obstacles:\n  - id: a\n    mesh: {vertices: [[0, 0, 0]], triangles: [[0, 1, 2]]}\n",
        3,
        51,
        "not a vertex index",
    )
    fails("obstacles:\n  - id: a\n    mesh: {scale: 1}\n", 3, 11, "either 'file' or 'vertices'")


def test_mesh_files(tmp_path):
    fails(
        "obstacles:\n  - id: a\n    mesh: {file: nothere.stl}\n",
        3,
        18,
        "mesh file 'nothere.stl' not found",
        base_dir=tmp_path,
    )
    (tmp_path / "junk.stl").write_text("this is not an stl")
    fails("obstacles:\n  - id: a\n    mesh: {file: junk.stl}\n", 3, 18, "junk.stl", base_dir=tmp_path)
    write_box_stl(tmp_path / "ok.stl")
    fails(
        "obstacles:\n  - id: a\n    mesh: {file: ok.stl, triangles: []}\n",
        3,
        26,
        "'triangles' next to 'file'",
        base_dir=tmp_path,
    )


def test_version_units_syntax_and_empty():
    fails("version: 2\nobstacles: []\n", 1, 10, "version")
    fails("units: inch\nobstacles: []\n", 1, 8, "unknown units")
    fails("obstacles:\n  - id: a\n   box: [1, 1, 1]\n", 3, 4, "YAML syntax error")
    fails("obstacles: [\n", 2, 1, "YAML syntax error")
    fails("", 1, 1, "empty file")
    fails("# only a comment\n", 1, 1, "empty file")


def test_sniff():
    assert YamlSceneLoader.sniff("# a scene\n\nobstacles:\n  - id: a\n")
    assert YamlSceneLoader.sniff("robot: {pose: {}}")
    assert not YamlSceneLoader.sniff("#Inventor V2.0 ascii\n")
    assert not YamlSceneLoader.sniff("name: sim\ncomponents: {}\n")
