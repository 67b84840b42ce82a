"""RViz markers of the scene, the planned path and the tcp trail (visualization_msgs conversions)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Point, Pose, Quaternion
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker

#: Colours (r, g, b, alpha): obstacles that are checked, shown-only shapes, the planned path, the trail.
OBSTACLE = (0.55, 0.6, 0.7, 0.6)
VISUAL_ONLY = (0.7, 0.7, 0.7, 0.25)
PATH = (0.1, 0.8, 0.2, 1.0)
TRAIL = (1.0, 0.5, 0.0, 1.0)


def _color(rgba: Sequence[float]) -> ColorRGBA:
    return ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _quaternion_product(a: Quaternion, b: Quaternion) -> Quaternion:
    return Quaternion(
        w=a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
        x=a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        y=a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        z=a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
    )


def _rotate(q: Quaternion, p: Point) -> np.ndarray:
    u, w = np.array([q.x, q.y, q.z]), q.w
    v = np.array([p.x, p.y, p.z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def compose(outer: Pose, inner: Pose) -> Pose:
    """`inner` (a pose relative to `outer`) in `outer`'s frame."""
    norm = outer.orientation.w**2 + outer.orientation.x**2 + outer.orientation.y**2 + outer.orientation.z**2
    rotation = outer.orientation if norm > 0 else Quaternion(w=1.0)
    x, y, z = _rotate(rotation, inner.position) + np.array([outer.position.x, outer.position.y, outer.position.z])
    orientation = (
        inner.orientation
        if (inner.orientation.w, inner.orientation.x, inner.orientation.y, inner.orientation.z) != (0.0, 0.0, 0.0, 0.0)
        else Quaternion(w=1.0)
    )
    return Pose(
        position=Point(x=float(x), y=float(y), z=float(z)), orientation=_quaternion_product(rotation, orientation)
    )


def scene_markers(objects: Iterable[Any], base_frame: str, stamp: Any) -> list[Marker]:
    """One marker per primitive and mesh of each `SceneObject` (namespace ``scene/<id>``)."""
    markers = []
    for obj in objects:
        frame = obj.header.frame_id or base_frame
        color = _color(VISUAL_ONLY if obj.visual_only else OBSTACLE)
        index = 0
        for primitive, pose in zip(obj.primitives, obj.primitive_poses):
            marker = Marker(
                ns=f"scene/{obj.id}", id=index, action=Marker.ADD, color=color, pose=compose(obj.pose, pose)
            )
            marker.header.frame_id, marker.header.stamp = frame, stamp
            d = list(primitive.dimensions)
            if primitive.type == SolidPrimitive.BOX and len(d) >= 3:
                marker.type = Marker.CUBE
                marker.scale.x, marker.scale.y, marker.scale.z = d[0], d[1], d[2]
            elif primitive.type == SolidPrimitive.SPHERE and d:
                marker.type = Marker.SPHERE
                marker.scale.x = marker.scale.y = marker.scale.z = 2.0 * d[0]
            elif primitive.type in (SolidPrimitive.CYLINDER, SolidPrimitive.CONE) and len(d) >= 2:
                marker.type = Marker.CYLINDER  # [height, radius]; a cone is drawn as its cylinder
                marker.scale.x = marker.scale.y = 2.0 * d[1]
                marker.scale.z = d[0]
            else:
                continue
            markers.append(marker)
            index += 1
        for mesh, pose in zip(obj.meshes, obj.mesh_poses):
            marker = Marker(
                ns=f"scene/{obj.id}",
                id=index,
                type=Marker.TRIANGLE_LIST,
                action=Marker.ADD,
                color=color,
                pose=compose(obj.pose, pose),
            )
            marker.header.frame_id, marker.header.stamp = frame, stamp
            marker.scale.x = marker.scale.y = marker.scale.z = 1.0
            marker.points = [mesh.vertices[i] for triangle in mesh.triangles for i in triangle.vertex_indices]
            markers.append(marker)
            index += 1
    return markers


def line_marker(
    ns: str, points: np.ndarray, frame: str, stamp: Any, rgba: Sequence[float], width_m: float = 0.004
) -> Marker:
    """A LINE_STRIP through `points` (shape (M, 3), m) in `frame`."""
    marker = Marker(ns=ns, id=0, type=Marker.LINE_STRIP, action=Marker.ADD, color=_color(rgba))
    marker.header.frame_id, marker.header.stamp = frame, stamp
    marker.pose.orientation.w = 1.0
    marker.scale.x = float(width_m)
    marker.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in np.asarray(points).reshape(-1, 3)]
    return marker


def deletions(gone: Iterable[tuple[str, int]], frame: str, stamp: Any) -> list[Marker]:
    """DELETE markers for the (namespace, id) pairs shown before and not any more."""
    markers = []
    for ns, marker_id in sorted(gone):
        marker = Marker(ns=ns, id=marker_id, action=Marker.DELETE)
        marker.header.frame_id, marker.header.stamp = frame, stamp
        markers.append(marker)
    return markers
