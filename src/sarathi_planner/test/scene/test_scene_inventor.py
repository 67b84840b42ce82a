"""Inventor / MPK scenes: transforms, units, shapes, includes, __triangulate__, the appendix B scene."""

import logging
import math
import pathlib

import numpy as np
import pytest

from sarathi_core.framework.errors import ErrorCode
from sarathi_planner.scene.errors import SceneError
from sarathi_planner.scene.inventor import InventorLoader, InventorOptions, axis_angle_matrix
from sarathi_planner.scene.loaders import load_scene
from sarathi_planner.scene.model import ShapeKind

HEADER = "#Inventor V2.0 ascii\n"
SCENES = pathlib.Path(__file__).resolve().parents[4] / "config" / "scenes"
TOL = 1e-9


def load(body, base_dir=pathlib.Path("."), options=None, source="<test>"):
    return InventorLoader(options).load(HEADER + body, source, base_dir)


def obstacle(body, **kwargs):
    """The parts of one obstacle 'o' made of `body`."""
    scene = load(f"DEF o mpkObstacle {{\n{body}\n}}\n", **kwargs)
    return scene.obstacles[0]


def only_part(body, **kwargs):
    (part,) = obstacle(body, **kwargs).parts
    return part


def rotation_z(angle):
    return axis_angle_matrix((0, 0, 1), angle)[:3, :3]


def fails(body, line, column, text, **kwargs):
    with pytest.raises(SceneError) as caught:
        load(body, **kwargs)
    error = caught.value
    assert error.code == ErrorCode.INVALID_SCENE
    assert (error.line, error.column) == (line, column), str(error)
    assert text in error.message and error.hint
    return error


# ---------------------------------------------------------------- transforms and units


def test_translation_then_rotation_turns_the_shape_in_place():
    part = only_part(
        "Translation { translation 100 0 0 }\nRotation { rotation 0 0 1 1.5707963267948966 }\n"
        "DEF __triangulate__ Cube { width 10 height 20 depth 30 }"
    )
    assert np.allclose(part.pose[:3, 3], [0.1, 0, 0], atol=TOL)
    assert np.allclose(part.pose[:3, :3], rotation_z(math.pi / 2), atol=TOL)


def test_rotation_then_translation_moves_along_the_turned_axis():
    part = only_part(
        "Rotation { rotation 0 0 1 1.5707963267948966 }\nTranslation { translation 100 0 0 }\n"
        "DEF __triangulate__ Cube { width 10 height 20 depth 30 }"
    )
    assert np.allclose(part.pose[:3, 3], [0, 0.1, 0], atol=TOL)
    assert np.allclose(part.pose[:3, :3], rotation_z(math.pi / 2), atol=TOL)


def test_separators_restore_the_transform_groups_do_not():
    parts = obstacle("""
        Translation { translation 100 0 0 }
        Separator {
            Translation { translation 0 100 0 }
            Separator { Translation { translation 0 0 100 } DEF __triangulate__ Sphere { radius 1 } }
            DEF __triangulate__ Sphere { radius 2 }
        }
        DEF __triangulate__ Sphere { radius 3 }
        Group { Translation { translation 0 0 -50 } }
        DEF __triangulate__ Sphere { radius 4 }
        TransformSeparator { Translation { translation 0 0 -50 } }
        DEF __triangulate__ Sphere { radius 5 }
    """).parts
    centres = {part.shape.dimensions[0]: part.pose[:3, 3] for part in parts}
    assert np.allclose(centres[0.001], [0.1, 0.1, 0.1], atol=TOL)
    assert np.allclose(centres[0.002], [0.1, 0.1, 0.0], atol=TOL)
    assert np.allclose(centres[0.003], [0.1, 0.0, 0.0], atol=TOL)
    assert np.allclose(centres[0.004], [0.1, 0.0, -0.05], atol=TOL)
    assert np.allclose(centres[0.005], [0.1, 0.0, -0.05], atol=TOL)


def test_rotations_accumulate_left_to_right():
    part = only_part("Rotation { rotation 0 0 1 0.3 }\nRotation { rotation 1 0 0 0.4 }\nDEF __triangulate__ Cube {}")
    expected = axis_angle_matrix((0, 0, 1), 0.3) @ axis_angle_matrix((1, 0, 0), 0.4)
    assert np.allclose(part.pose, expected, atol=TOL)


def test_scale_scales_later_translations_and_dimensions_only():
    part = only_part(
        "Scale { scaleFactor 2 3 4 }\nTranslation { translation 10 10 10 }\n"
        "DEF __triangulate__ Cube { width 10 height 10 depth 10 }"
    )
    assert np.allclose(part.pose[:3, 3], [0.02, 0.03, 0.04], atol=TOL)
    assert part.shape.kind is ShapeKind.BOX
    assert np.allclose(part.shape.dimensions, [0.02, 0.03, 0.04], atol=TOL)


def test_millimetres_become_metres_and_the_unit_is_an_option():
    part = only_part("Translation { translation 1000 -250 5 }\nDEF __triangulate__ Cube { width 1 height 2 depth 3 }")
    assert np.allclose(part.pose[:3, 3], [1.0, -0.25, 0.005], atol=TOL)
    assert np.allclose(part.shape.dimensions, [0.001, 0.002, 0.003], atol=TOL)
    metres = only_part(
        "Translation { translation 1 2 3 }\nDEF __triangulate__ Sphere {}", options=InventorOptions(length_unit_m=1.0)
    )
    assert np.allclose(metres.pose[:3, 3], [1, 2, 3]) and metres.shape.dimensions == (1.0,)


def test_transform_node_equals_its_translation_rotation_scale():
    combined = only_part(
        "Transform { translation 10 20 30 rotation 0 1 0 0.7 scaleFactor 2 2 2 }\n"
        "DEF __triangulate__ Sphere { radius 5 }"
    )
    separate = only_part(
        "Translation { translation 10 20 30 }\nRotation { rotation 0 1 0 0.7 }\n"
        "Scale { scaleFactor 2 2 2 }\nDEF __triangulate__ Sphere { radius 5 }"
    )
    assert np.allclose(combined.pose, separate.pose, atol=TOL)
    assert combined.shape.dimensions == pytest.approx((0.01,)) == separate.shape.dimensions


def test_transform_centre_rotates_about_that_point():
    part = only_part("Transform { rotation 0 0 1 3.141592653589793 center 100 0 0 }\nDEF __triangulate__ Cube {}")
    assert np.allclose(part.pose[:3, 3], [0.2, 0, 0], atol=TOL)


def test_matrix_transform_and_rotation_xyz():
    part = only_part(
        "MatrixTransform { matrix 1 0 0 0  0 1 0 0  0 0 1 0  10 20 30 1 }\n"
        "RotationXYZ { axis Z angle 1.5707963267948966 }\nDEF __triangulate__ Cube {}"
    )
    assert np.allclose(part.pose[:3, 3], [0.01, 0.02, 0.03], atol=TOL)
    assert np.allclose(part.pose[:3, :3], rotation_z(math.pi / 2), atol=TOL)


def test_zero_rotation_axis_is_no_rotation():
    part = only_part("Rotation { rotation 0 0 0 -1.5707 }\nDEF __triangulate__ Cube {}")
    assert np.allclose(part.pose, np.eye(4))


# ---------------------------------------------------------------- shapes


def test_defaults_of_the_shapes():
    box, cylinder, sphere = obstacle("DEF __triangulate__ Group { Cube {} Cylinder {} Sphere {} }").parts
    assert box.shape.dimensions == pytest.approx((0.002, 0.002, 0.002))
    assert cylinder.shape.dimensions == pytest.approx((0.001, 0.002))
    assert sphere.shape.dimensions == pytest.approx((0.001,))


def test_an_inventor_cylinder_lies_along_y():
    part = only_part("DEF __triangulate__ Cylinder { radius 10 height 40 }")
    assert part.shape.kind is ShapeKind.CYLINDER
    assert np.allclose(part.pose[:3, 2], [0, 1, 0], atol=TOL)  # our axis (z) is Inventor's y
    assert np.isclose(np.linalg.det(part.pose[:3, :3]), 1.0)


def test_a_scale_along_the_cylinder_axis_is_fine_across_it_is_refused():
    part = only_part("Scale { scaleFactor 2 3 2 }\nDEF __triangulate__ Cylinder { radius 10 height 40 }")
    assert part.shape.dimensions == pytest.approx((0.02, 0.12))
    fails("DEF o mpkObstacle {\nScale { scaleFactor 2 1 1 }\nDEF __triangulate__ Cylinder {}\n}", 4, 21, "elliptic")


def test_non_uniform_scale_on_a_sphere_is_refused():
    error = fails(
        "DEF o mpkObstacle {\n  Scale { scaleFactor 1 2 1 }\n  DEF __triangulate__ Sphere { radius 5 }\n}",
        4,
        23,
        "ellipsoid",
    )
    assert "same factor" in error.hint


def test_uniform_and_mirrored_scales_keep_primitives():
    part = only_part("Scale { scaleFactor -2 2 2 }\nDEF __triangulate__ Sphere { radius 5 }")
    assert part.shape.dimensions == pytest.approx((0.01,)) and np.linalg.det(part.pose[:3, :3]) == pytest.approx(1)
    box = only_part("Scale { scaleFactor 1 -1 1 }\nDEF __triangulate__ Cube { width 10 height 20 depth 30 }")
    assert box.shape.dimensions == pytest.approx((0.01, 0.02, 0.03))
    assert np.linalg.det(box.pose[:3, :3]) == pytest.approx(1)


def test_a_sheared_cube_becomes_its_exact_parallelepiped():
    part = only_part(
        "Translation { translation 5 0 0 }\nScale { scaleFactor 2 1 1 }\n"
        "Rotation { rotation 0 0 1 0.7853981633974483 }\n"
        "DEF __triangulate__ Cube { width 10 height 10 depth 10 }"
    )
    assert part.shape.kind is ShapeKind.MESH and part.shape.triangles.shape == (12, 3)
    world = part.shape.vertices + part.pose[:3, 3]
    half = 0.005 * math.sqrt(2)
    assert np.allclose(world.min(axis=0), [0.005 - 2 * half, -half, -0.005], atol=TOL)
    assert np.allclose(world.max(axis=0), [0.005 + 2 * half, half, 0.005], atol=TOL)


def test_a_zero_scale_is_refused():
    fails("DEF o mpkObstacle {\nScale { scaleFactor 0 1 1 }\nDEF __triangulate__ Cube {}\n}", 4, 21, "flatten")


def test_non_positive_dimensions_are_refused():
    fails("DEF o mpkObstacle { DEF __triangulate__ Cube { width -10 } }", 2, 48, "greater than 0")


def test_indexed_face_set_becomes_a_mesh_in_metres():
    part = only_part(
        "Translation { translation 0 0 100 }\nCoordinate3 { point [0 0 0, 10 0 0, 10 10 0, 0 10 0] }\n"
        "DEF __triangulate__ IndexedFaceSet { coordIndex [0, 1, 2, 3, -1] }"
    )
    assert part.shape.kind is ShapeKind.MESH
    assert part.shape.triangles.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert np.allclose(part.shape.vertices[2] + part.pose[:3, 3], [0.01, 0.01, 0.1])


def test_use_repeats_a_node_with_the_current_transform():
    parts = obstacle(
        "DEF peg Separator { DEF __triangulate__ Cube { width 10 } }\nTranslation { translation 0 0 500 }\nUSE peg"
    ).parts
    assert len(parts) == 2 and np.allclose(parts[1].pose[:3, 3], [0, 0, 0.5])
    assert parts[0].shape == parts[1].shape


def test_switch_selects_children():
    parts = obstacle(
        "DEF __triangulate__ Group {\n Switch { Cube {} Sphere {} }\n"
        " Switch { whichChild 1 Cube {} Sphere {} }\n Switch { whichChild -3 Cube {} Sphere {} } }"
    ).parts
    assert [p.shape.kind for p in parts] == [ShapeKind.SPHERE, ShapeKind.BOX, ShapeKind.SPHERE]


# ---------------------------------------------------------------- __triangulate__ and MPK nodes


def test_triangulate_marks_checked_shapes_and_a_mixed_obstacle_splits():
    scene = load("""
DEF rack mpkObstacle {
    DEF __triangulate__ Cube { width 100 }
    Sphere { radius 10 }
    Separator { Translation { translation 0 0 10 } Cube {} }
}
DEF ghost mpkObstacle { Sphere { radius 10 } }
DEF solid mpkObstacle { DEF __triangulate__ Separator { Cube {} Sphere {} } }
""")
    by_id = {o.id: o for o in scene.obstacles}
    assert list(by_id) == ["rack", "rack.visual", "ghost", "solid"]
    assert by_id["rack"].check_collision and len(by_id["rack"].parts) == 1
    assert not by_id["rack.visual"].check_collision and len(by_id["rack.visual"].parts) == 2
    assert not by_id["ghost"].check_collision
    assert by_id["solid"].check_collision and len(by_id["solid"].parts) == 2


def test_robot_pose_file_and_rotation():
    scene = load(
        "Translation { translation 0 0 1000 }\n"
        'DEF robot mpkRobot { fileName "arm.rob" translation 10 20 30 rotation 0 0 1 1.5707963267948966 }'
    )
    assert scene.robot_file == "arm.rob"
    assert np.allclose(scene.robot_pose[:3, 3], [0.01, 0.02, 1.03], atol=TOL)
    assert np.allclose(scene.robot_pose[:3, :3], rotation_z(math.pi / 2), atol=TOL)


def test_shapes_outside_obstacles_are_not_part_of_the_scene():
    scene = load("DEF __triangulate__ Cube {}\nDEF o mpkObstacle { DEF __triangulate__ Sphere {} }")
    assert [o.id for o in scene.obstacles] == ["o"]


def test_unknown_nodes_in_obstacles_are_skipped_with_one_warning(caplog):
    with caplog.at_level(logging.WARNING, "sarathi_planner.scene.inventor"):
        scene = load(
            "DEF o mpkObstacle {\n Material { diffuseColor 1 0 0 }\n DrawStyle { style LINES }\n"
            " Material { }\n DEF __triangulate__ Cube {}\n}"
        )
    assert len(scene.obstacles[0].parts) == 1
    (record,) = [r for r in caplog.records if "skipped" in r.getMessage()]
    assert "DrawStyle (1" in record.getMessage() and "Material (2, first at <test>:3:2)" in record.getMessage()


def test_an_unreadable_collision_shape_is_an_error_not_a_silent_gap():
    fails("DEF o mpkObstacle {\n  DEF __triangulate__ Cone { bottomRadius 4 height 8 }\n}", 3, 23, "Cone")


def test_mpk_errors():
    fails("DEF a mpkObstacle { Cube {} }\nDEF a mpkObstacle { Sphere {} }", 3, 7, "duplicate obstacle id 'a'")
    fails("mpkRobot { }\nmpkRobot { }", 3, 1, "second mpkRobot")
    fails("DEF a mpkObstacle { DEF b mpkObstacle { } }", 2, 27, "inside the mpkObstacle 'a'")
    fails("File { }", 2, 1, "File without name")


# ---------------------------------------------------------------- includes


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_file_includes_are_relative_to_the_including_file(tmp_path):
    write(tmp_path / "parts" / "peg.iv", HEADER + 'Translation { translation 0 0 100 }\nFile { name "tip.iv" }\n')
    write(tmp_path / "parts" / "tip.iv", HEADER + "Sphere { radius 10 }\n")
    main = write(
        tmp_path / "scene" / "main.iv",
        HEADER + "DEF peg mpkObstacle {\n"
        '  Translation { translation 1000 0 0 }\n  DEF __triangulate__ File { name "../parts/peg.iv" }\n'
        "  Cube { }\n}\n",
    )
    scene = load_scene(main)
    sphere, cube = scene.obstacles[0].parts, scene.obstacles[1].parts
    assert [o.id for o in scene.obstacles] == ["peg", "peg.visual"]
    assert sphere[0].shape.kind is ShapeKind.SPHERE and np.allclose(sphere[0].pose[:3, 3], [1, 0, 0.1])
    # File acts as a group (SoFile): the included Translation carries on after it
    assert np.allclose(cube[0].pose[:3, 3], [1, 0, 0.1])


def test_mpk_include_file_reads_whole_scenes_in_a_separator(tmp_path):
    write(
        tmp_path / "more.iv",
        HEADER + "Translation { translation 0 0 100 }\nDEF extra mpkObstacle { DEF __triangulate__ Cube {} }\n",
    )
    main = write(
        tmp_path / "main.iv",
        HEADER + 'mpkIncludeFile { fileName "more.iv" }\nDEF own mpkObstacle { DEF __triangulate__ Cube {} }\n',
    )
    scene = load_scene(str(main))
    extra, own = scene.obstacles
    assert np.allclose(extra.parts[0].pose[:3, 3], [0, 0, 0.1]) and np.allclose(own.parts[0].pose, np.eye(4))


def test_missing_include_file_says_where_it_looked(tmp_path):
    main = write(tmp_path / "main.iv", HEADER + 'DEF t mpkObstacle {\n  File { name "nothere.iv" }\n}\n')
    with pytest.raises(SceneError) as caught:
        load_scene(main)
    error = caught.value
    assert (error.source, error.line, error.column) == (str(main), 3, 10)
    assert "missing include file 'nothere.iv'" in error.message and str(tmp_path) in error.hint


def test_recursive_includes_are_refused(tmp_path):
    write(tmp_path / "a.iv", HEADER + 'DEF o mpkObstacle { File { name "b.iv" } }\n')
    write(tmp_path / "b.iv", HEADER + '\nFile { name "a.iv" }\n')
    with pytest.raises(SceneError) as caught:
        load_scene(tmp_path / "a.iv")
    error = caught.value
    assert "recursive include: a.iv -> b.iv -> a.iv" in error.message
    assert (pathlib.Path(error.source).name, error.line, error.column) == ("b.iv", 3, 8)
    assert "included at" in error.message
    write(tmp_path / "self.iv", HEADER + 'File { name "self.iv" }\n')
    with pytest.raises(SceneError, match="recursive include: self.iv -> self.iv"):
        load_scene(tmp_path / "self.iv")


def test_errors_in_included_files_point_into_them(tmp_path):
    write(tmp_path / "bad.iv", HEADER + "Cube { width 1\n  colour 3 }\n")
    main = write(tmp_path / "main.iv", HEADER + 'DEF o mpkObstacle { File { name "bad.iv" } }\n')
    with pytest.raises(SceneError) as caught:
        load_scene(main)
    error = caught.value
    assert (pathlib.Path(error.source).name, error.line, error.column) == ("bad.iv", 3, 3)
    assert f"included at {main}:2:28" in error.message


def test_included_file_needs_its_header(tmp_path):
    write(tmp_path / "nohead.iv", "Cube {}\n")
    main = write(tmp_path / "main.iv", HEADER + 'DEF o mpkObstacle { File { name "nohead.iv" } }\n')
    with pytest.raises(SceneError, match="missing header"):
        load_scene(main)


# ---------------------------------------------------------------- the complete scene of appendix B.3.3


@pytest.fixture(scope="module")
def appendix_b():
    return load_scene(SCENES / "appendix_b" / "kuka_scene.iv")


def test_appendix_b_obstacles_and_robot(appendix_b):
    assert [(o.id, o.check_collision, len(o.parts)) for o in appendix_b.obstacles] == [
        ("box", True, 1),
        ("cyl", True, 1),
        ("table", True, 1),
    ]
    assert appendix_b.robot_file == "kuka.rob"
    expected_robot = np.eye(4)
    # the file's translation (-100, 85, 185) mm places MPK's kuka.rob origin, 185 mm above the
    # base's underside; Sarathi's URDF base_link is the underside: on the table top, z = 0
    expected_robot[:3, 3] = [-0.1, 0.085, 0.0]
    assert np.allclose(appendix_b.robot_pose, expected_robot, rtol=0, atol=TOL)


def test_appendix_b_box(appendix_b):
    (part,) = appendix_b.obstacle("box").parts
    assert part.shape.kind is ShapeKind.BOX
    assert np.allclose(part.shape.dimensions, [0.12, 0.12, 0.12], rtol=0, atol=TOL)
    assert np.allclose(part.pose[:3, 3], [0.15, 0.15, 0.06], rtol=0, atol=TOL)
    assert np.allclose(part.pose[:3, :3], np.eye(3), rtol=0, atol=TOL)


def test_appendix_b_cylinder_stands_almost_upright(appendix_b):
    (part,) = appendix_b.obstacle("cyl").parts
    assert part.shape.kind is ShapeKind.CYLINDER
    assert np.allclose(part.shape.dimensions, [0.12, 0.2], rtol=0, atol=TOL)
    assert np.allclose(part.pose[:3, 3], [0.15, 0.15, 0.5], rtol=0, atol=TOL)
    # Rotation {1 0 0 -1.57} of Inventor's y axis: Rx(-1.57) e_y = (0, cos 1.57, -sin 1.57)
    axis = part.pose[:3, 2]
    assert np.allclose(axis, [0.0, math.cos(1.57), -math.sin(1.57)], rtol=0, atol=TOL)
    assert np.allclose(axis, [0.0, 7.963267107332633e-04, -0.9999996829318346], rtol=0, atol=TOL)
    tilt_from_vertical = math.acos(abs(axis[2]))
    assert tilt_from_vertical == pytest.approx(math.pi / 2 - 1.57, abs=TOL)  # 0.8 mrad
    expected = axis_angle_matrix((1, 0, 0), -1.57 - math.pi / 2)  # = Rx(-1.57) · Rx(-pi/2)
    assert np.allclose(part.pose[:3, :3], expected[:3, :3], rtol=0, atol=TOL)


def test_appendix_b_table(appendix_b):
    (part,) = appendix_b.obstacle("table").parts
    assert part.shape.kind is ShapeKind.BOX
    assert np.allclose(part.shape.dimensions, [1.2, 1.2, 0.01], rtol=0, atol=TOL)
    assert np.allclose(part.pose[:3, 3], [0.0, 0.0, -0.005], rtol=0, atol=TOL)
    assert np.allclose(part.pose[:3, :3], np.eye(3), rtol=0, atol=TOL)
    assert "kuka_scene.iv:29" in appendix_b.obstacle("table").source


def test_appendix_b_yaml_is_the_same_scene(appendix_b):
    same = load_scene(SCENES / "appendix_b.yaml")
    assert [o.id for o in same.obstacles] == [o.id for o in appendix_b.obstacles]
    assert same.robot_file == appendix_b.robot_file
    assert np.allclose(same.robot_pose, appendix_b.robot_pose, rtol=0, atol=TOL)
    for mine, theirs in zip(same.obstacles, appendix_b.obstacles):
        assert mine.check_collision == theirs.check_collision
        for a, b in zip(mine.parts, theirs.parts):
            assert a.shape.kind is b.shape.kind
            assert np.allclose(a.shape.dimensions, b.shape.dimensions, rtol=0, atol=TOL)
            assert np.allclose(a.pose, b.pose, rtol=0, atol=TOL)
