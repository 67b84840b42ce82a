"""sarathi_msgs scene messages <-> the scene core types (`sarathi_planner.scene.model`).

Scene poses are in the world frame, where the robot stands at ``scene.robot_pose``.
A SceneObject whose header.frame_id is empty or the robot's base frame is given
relative to the robot's base; ``world`` means the world frame.
"""

from __future__ import annotations

import pathlib

import numpy as np
from geometry_msgs.msg import Point
from shape_msgs.msg import Mesh, MeshTriangle, SolidPrimitive

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.poses import matrix_to_pose, pose_to_matrix
from sarathi_msgs.msg import SceneObject
from sarathi_msgs.msg import SceneUpdate as SceneUpdateMsg
from sarathi_msgs.srv import SetScene
from sarathi_planner.scene.loaders import load_scene
from sarathi_planner.scene.model import Obstacle, Part, Scene, Shape, ShapeKind
from sarathi_planner.scene.updates import SceneUpdate


def _bad(message: str, hint: str) -> SarathiError:
    return SarathiError(message, hint=hint, code=ErrorCode.INVALID_SCENE)


def obstacle_from_msg(msg: SceneObject, robot_pose: np.ndarray) -> Obstacle:
    if not msg.id:
        raise _bad("a scene object has no id", "give every object a unique id")
    frame = msg.header.frame_id.lstrip("/")
    base = np.eye(4) if frame == "world" else robot_pose
    try:
        object_pose = base @ pose_to_matrix(msg.pose)
        parts = []
        if len(msg.primitive_poses) != len(msg.primitives) or len(msg.mesh_poses) != len(msg.meshes):
            raise _bad(
                f"object '{msg.id}': one pose per primitive and per mesh is needed",
                "fill primitive_poses / mesh_poses alongside primitives / meshes",
            )
        for primitive, pose in zip(msg.primitives, msg.primitive_poses, strict=True):
            parts.append(Part(_primitive(primitive, msg.id), object_pose @ pose_to_matrix(pose)))
        for mesh, pose in zip(msg.meshes, msg.mesh_poses, strict=True):
            vertices = np.array([[p.x, p.y, p.z] for p in mesh.vertices], float)
            triangles = np.array([list(t.vertex_indices) for t in mesh.triangles], np.int64)
            if len(triangles) == 0 or triangles.max(initial=0) >= len(vertices):
                raise _bad(
                    f"object '{msg.id}': a mesh has no triangles or bad vertex indices",
                    "give triangles that index the mesh's vertices",
                )
            parts.append(Part(Shape.mesh(vertices, triangles), object_pose @ pose_to_matrix(pose)))
    except ValueError as exc:
        raise _bad(f"object '{msg.id}': {exc}", "give finite positions and non-zero quaternions") from exc
    if not parts:
        raise _bad(f"object '{msg.id}' has no primitives and no meshes", "give it at least one shape")
    return Obstacle(msg.id, tuple(parts), check_collision=not msg.visual_only, source="message")


def _primitive(primitive: SolidPrimitive, obstacle_id: str) -> Shape:
    d = list(primitive.dimensions)
    if not all(np.isfinite(v) and v > 0 for v in d):
        raise _bad(f"object '{obstacle_id}': dimensions must be positive numbers, got {d}", "use metres")
    if primitive.type == SolidPrimitive.BOX and len(d) == 3:
        return Shape.box(*d)
    if primitive.type == SolidPrimitive.SPHERE and len(d) == 1:
        return Shape.sphere(d[0])
    if primitive.type == SolidPrimitive.CYLINDER and len(d) == 2:
        return Shape.cylinder(radius=d[SolidPrimitive.CYLINDER_RADIUS], height=d[SolidPrimitive.CYLINDER_HEIGHT])
    raise _bad(
        f"object '{obstacle_id}': unsupported primitive type {primitive.type} with {len(d)} dimensions",
        "use BOX [x, y, z], SPHERE [radius] or CYLINDER [height, radius]",
    )


def obstacle_msg(obstacle: Obstacle, robot_pose: np.ndarray, base_frame: str) -> SceneObject:
    """An obstacle as a SceneObject in the robot's base frame."""
    to_base = np.linalg.inv(robot_pose)
    msg = SceneObject(id=obstacle.id, visual_only=not obstacle.check_collision)
    msg.header.frame_id = base_frame
    msg.pose.orientation.w = 1.0
    for part in obstacle.parts:
        pose = matrix_to_pose(to_base @ part.pose)
        shape = part.shape
        if shape.kind == ShapeKind.MESH:
            vertices, triangles = shape.vertices, shape.triangles
            if vertices is None or triangles is None:
                raise SarathiError(
                    f"obstacle '{obstacle.id}' has a mesh without vertices or triangles",
                    code=ErrorCode.INVALID_SCENE,
                    hint="a mesh needs vertices (n, 3) and triangles (m, 3) indexing them",
                )
            msg.meshes.append(
                Mesh(
                    vertices=[Point(x=float(x), y=float(y), z=float(z)) for x, y, z in vertices],
                    triangles=[MeshTriangle(vertex_indices=[int(i) for i in t]) for t in triangles],
                )
            )
            msg.mesh_poses.append(pose)
            continue
        primitive = SolidPrimitive()
        if shape.kind == ShapeKind.BOX:
            primitive.type, primitive.dimensions = SolidPrimitive.BOX, list(shape.dimensions)
        elif shape.kind == ShapeKind.SPHERE:
            primitive.type, primitive.dimensions = SolidPrimitive.SPHERE, list(shape.dimensions)
        else:
            radius, height = shape.dimensions
            primitive.type, primitive.dimensions = SolidPrimitive.CYLINDER, [height, radius]
        msg.primitives.append(primitive)
        msg.primitive_poses.append(pose)
    return msg


def scene_from_request(request: SetScene.Request, current: Scene) -> Scene:
    """The scene a SetScene request asks for (REPLACE or ADD to `current`)."""
    if request.mode not in (SetScene.Request.REPLACE, SetScene.Request.ADD):
        raise _bad(f"unknown mode {request.mode}", "use SetScene.Request.REPLACE (0) or ADD (1)")
    if request.file_path and request.content:
        raise _bad("give file_path or content, not both", "one scene source per request")
    loaded = None
    if request.file_path:
        loaded = load_scene(pathlib.Path(request.file_path), request.format or None)
    elif request.content:
        loaded = load_scene(request.content, request.format or None)
    if loaded is None and not request.objects and request.mode == SetScene.Request.ADD:
        raise _bad("the request has no scene file, no content and no objects", "give at least one of them")
    if request.mode == SetScene.Request.REPLACE:
        scene = loaded if loaded is not None else Scene(robot_pose=current.robot_pose)
    else:
        scene = current
        for obstacle in loaded.obstacles if loaded is not None else ():
            scene = scene.with_obstacle(obstacle)
    ids = [o.id for o in request.objects]
    if len(set(ids)) != len(ids):
        raise _bad("two objects of the request have the same id", "give every object a unique id")
    for msg in request.objects:
        scene = scene.with_obstacle(obstacle_from_msg(msg, scene.robot_pose))
    return scene


def update_from_msg(msg: SceneUpdateMsg, robot_pose: np.ndarray) -> SceneUpdate:
    if msg.operation == SceneUpdateMsg.ADD:
        return SceneUpdate.add(obstacle_from_msg(msg.object, robot_pose))
    if msg.operation == SceneUpdateMsg.MOVE:
        frame = msg.object.header.frame_id.lstrip("/")
        base = np.eye(4) if frame == "world" else robot_pose
        return SceneUpdate.move(msg.object.id, pose=base @ pose_to_matrix(msg.object.pose))
    if msg.operation == SceneUpdateMsg.REMOVE:
        return SceneUpdate.remove(msg.object.id)
    if msg.operation == SceneUpdateMsg.CLEAR:
        return SceneUpdate.clear()
    raise _bad(f"unknown scene update operation {msg.operation}", "use ADD, MOVE, REMOVE or CLEAR")
