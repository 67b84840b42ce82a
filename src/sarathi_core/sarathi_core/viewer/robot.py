"""What the viewer draws of a robot: the visuals of any URDF as triangle meshes, posed by forward kinematics.

Pure Python (numpy, trimesh; no ROS). `robot_visuals` reads every ``<visual>`` of a URDF text:
boxes, cylinders (axis along the visual's z) and spheres become meshes made here, ``<mesh>``
files are loaded with trimesh (``package://`` through the ament index, ``file://``, absolute or
relative paths). A mesh it cannot find or read is drawn as a placeholder box, with a warning
that names the link and the file; nothing else is affected. Each `Visual` holds its vertices
in its link's frame (the visual's origin applied), so posing the robot is one transform per
link: `LinkPoser` gives them, from `sarathi_core.robot.kinematics.Kinematics`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import pathlib
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin
import trimesh
import trimesh.creation

from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.robot.poses import matrix_to_quaternion

logger = logging.getLogger(__name__)

#: colour of a visual without a material, RGB 0..255
DEFAULT_RGB = (170, 170, 175)
#: side of the placeholder box drawn for a mesh that cannot be loaded, m (times the mesh's scale)
PLACEHOLDER_SIDE_M = 0.05
#: segments around a cylinder and subdivisions of a sphere
CYLINDER_SECTIONS = 32
SPHERE_SUBDIVISIONS = 2


@dataclasses.dataclass(frozen=True, eq=False)
class Visual:
    """One drawable part of a link.

    Attributes:
        link: the URDF link it belongs to.
        kind: "box", "cylinder", "sphere", "mesh" or "placeholder" (a mesh that could not be loaded).
        vertices: shape (v, 3), m, in the link's frame; faces: shape (f, 3), vertex indices.
        rgb: colour, 0..255; opacity: 0..1.
        source: the mesh file ("" for a primitive).
    """

    link: str
    kind: str
    vertices: np.ndarray
    faces: np.ndarray
    rgb: tuple[int, int, int]
    opacity: float = 1.0
    source: str = ""


@dataclasses.dataclass(frozen=True, eq=False)
class RobotVisuals:
    """The visuals of a robot, and what could not be drawn as described (one sentence each)."""

    visuals: tuple[Visual, ...]
    warnings: tuple[str, ...]

    @property
    def links(self) -> tuple[str, ...]:
        """The links that have visuals, in document order."""
        return tuple(dict.fromkeys(v.link for v in self.visuals))


def transform(xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    """The 4x4 transform of a URDF origin: translation `xyz` (m), fixed-axis roll, pitch, yaw (rad)."""
    out = np.eye(4)
    out[:3, :3] = pin.rpy.rpyToMatrix(*(float(v) for v in rpy))
    out[:3, 3] = xyz
    return out


def wxyz_of(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of a 3x3 rotation matrix (viser's order)."""
    x, y, z, w = matrix_to_quaternion(rotation)
    return (w, x, y, z)


def _floats(text: str | None, count: int, default: Sequence[float]) -> list[float]:
    if not text:
        return list(default)
    values = [float(v) for v in text.split()]
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError(f"expected {count} finite numbers, got '{text}'")
    return values


def primitive_mesh(kind: str, dimensions: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v, 3), m, and faces (f, 3) of a box (full sides x, y, z), a cylinder (radius, length;
    axis along z, centred) or a sphere (radius,), centred at the origin."""
    if kind == "box":
        mesh = trimesh.creation.box(extents=list(dimensions))
    elif kind == "cylinder":
        radius, length = dimensions
        mesh = trimesh.creation.cylinder(radius=radius, height=length, sections=CYLINDER_SECTIONS)
    elif kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=dimensions[0])
    else:
        raise ValueError(f"no primitive '{kind}'")
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)


def resolve_mesh_path(uri: str, base_dir: pathlib.Path | None = None) -> pathlib.Path:
    """The file a URDF mesh `uri` names: ``package://pkg/path`` (the package's share directory from the
    ament index), ``file:///abs``, an absolute path, or a path relative to `base_dir`.

    Raises:
        FileNotFoundError: no such package or file.
    """
    if uri.startswith("package://"):
        package, _, rest = uri.removeprefix("package://").partition("/")
        try:
            from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        except ImportError:  # no ament index here: no package can be found
            raise FileNotFoundError(f"package '{package}' (no ament index)") from None
        try:
            path = pathlib.Path(get_package_share_directory(package)) / rest
        except (PackageNotFoundError, ValueError, LookupError):
            raise FileNotFoundError(f"package '{package}' is not installed") from None
    elif uri.startswith("file://"):
        path = pathlib.Path(uri.removeprefix("file://"))
    else:
        path = pathlib.Path(uri)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
    if not path.is_file():
        raise FileNotFoundError(str(path))
    return path


def load_mesh(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v, 3) and faces (f, 3) of a mesh file (STL, OBJ, DAE, PLY, ...: what trimesh reads), in
    its own units; every geometry of a scene file concatenated. Raises ValueError for a file without triangles."""
    try:
        loaded: Any = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # noqa: BLE001 - any reader error means: cannot draw it
        raise ValueError(f"trimesh cannot read it: {exc}") from exc
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=float).reshape(-1, 3)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if not len(vertices) or not len(faces):
        raise ValueError("it holds no triangles")
    return vertices, faces


def _apply(matrix: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    return vertices @ matrix[:3, :3].T + matrix[:3, 3]


def _colours(root: ElementTree.Element) -> dict[str, tuple[tuple[int, int, int], float]]:
    named = {}
    for material in root.findall("material"):
        colour = _colour_of(material)
        if colour is not None:
            named[material.get("name", "")] = colour
    return named


def _colour_of(material: ElementTree.Element) -> tuple[tuple[int, int, int], float] | None:
    element = material.find("color")
    if element is None:
        return None
    try:
        r, g, b, a = _floats(element.get("rgba"), 4, (0.7, 0.7, 0.7, 1.0))
    except ValueError:
        return None
    rgb = tuple(int(round(255 * min(1.0, max(0.0, v)))) for v in (r, g, b))
    return (rgb[0], rgb[1], rgb[2]), min(1.0, max(0.0, a))


def robot_visuals(
    urdf: str,
    base_dir: pathlib.Path | None = None,
    resolve: Callable[[str, pathlib.Path | None], pathlib.Path] = resolve_mesh_path,
) -> RobotVisuals:
    """Every ``<visual>`` of the URDF text `urdf` as a `Visual` in its link's frame.

    Args:
        base_dir: where relative mesh paths start (the URDF's directory, when known).
        resolve: maps a mesh URI to a file (raises FileNotFoundError); default `resolve_mesh_path`.

    Raises:
        SarathiError: INVALID_REQUEST for text that is not XML.
    """
    try:
        root = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as exc:
        raise SarathiError(
            f"the URDF is not valid XML: {exc}", hint="check /robot_description", code=ErrorCode.INVALID_REQUEST
        ) from exc
    named = _colours(root)
    visuals: list[Visual] = []
    warnings: list[str] = []
    for link in root.findall("link"):
        name = link.get("name", "")
        for index, element in enumerate(link.findall("visual")):
            try:
                visual = _visual(name, element, named, base_dir, resolve, warnings)
            except ValueError as exc:
                warnings.append(f"link '{name}' visual {index}: {exc}; not drawn")
                continue
            if visual is not None:
                visuals.append(visual)
    for warning in warnings:
        logger.warning(warning)
    return RobotVisuals(tuple(visuals), tuple(warnings))


def _visual(
    link: str,
    element: ElementTree.Element,
    named: dict[str, tuple[tuple[int, int, int], float]],
    base_dir: pathlib.Path | None,
    resolve: Callable[[str, pathlib.Path | None], pathlib.Path],
    warnings: list[str],
) -> Visual | None:
    origin = element.find("origin")
    pose = (
        transform(_floats(origin.get("xyz"), 3, (0, 0, 0)), _floats(origin.get("rpy"), 3, (0, 0, 0)))
        if origin is not None
        else np.eye(4)
    )
    rgb, opacity = DEFAULT_RGB, 1.0
    material = element.find("material")
    if material is not None:
        colour = _colour_of(material) or named.get(material.get("name", ""))
        if colour is not None:
            rgb, opacity = colour
    geometry = element.find("geometry")
    shape = geometry[0] if geometry is not None and len(geometry) else None
    if shape is None:
        raise ValueError("no geometry")
    source = ""
    if shape.tag == "box":
        kind = "box"
        vertices, faces = primitive_mesh("box", _floats(shape.get("size"), 3, ()))
    elif shape.tag == "cylinder":
        kind = "cylinder"
        vertices, faces = primitive_mesh("cylinder", [float(shape.get("radius", "")), float(shape.get("length", ""))])
    elif shape.tag == "sphere":
        kind = "sphere"
        vertices, faces = primitive_mesh("sphere", [float(shape.get("radius", ""))])
    elif shape.tag == "mesh":
        source = shape.get("filename", "")
        scale = np.array(_floats(shape.get("scale"), 3, (1, 1, 1)))
        try:
            vertices, faces = load_mesh(resolve(source, base_dir))
            kind = "mesh"
            vertices = vertices * scale
        except (FileNotFoundError, ValueError) as exc:
            what = "cannot be found" if isinstance(exc, FileNotFoundError) else f"cannot be read ({exc})"
            warnings.append(f"link '{link}': mesh '{source}' {what}; drawn as a placeholder box")
            kind = "placeholder"
            vertices, faces = primitive_mesh("box", np.abs(scale) * PLACEHOLDER_SIDE_M)
    else:
        raise ValueError(f"unknown geometry <{shape.tag}>")
    if not np.all(np.isfinite(vertices)):
        raise ValueError("its geometry is not finite")
    return Visual(link, kind, _apply(pose, vertices), faces, rgb, opacity, source)


class LinkPoser:
    """Poses of the links of one robot model for joint values that arrive by name.

    Args:
        kinematics: a `sarathi_core.robot.kinematics.Kinematics` of the same URDF (``joint_names``,
            ``neutral``, ``links``, ``fk(q, link)`` -> 4x4 in the model's root frame, m).
        links: the links to pose (those with visuals).
    """

    def __init__(self, kinematics: Any, links: Sequence[str]) -> None:
        self._kinematics = kinematics
        known = set(kinematics.links)
        self.links = tuple(link for link in links if link in known)
        #: every joint of the model, in the order of `q`
        self.joint_names: tuple[str, ...] = tuple(kinematics.joint_names)
        self._index = {name: i for i, name in enumerate(self.joint_names)}
        #: the joint values taken last, shape (n,), rad
        self.q = np.array(kinematics.neutral, dtype=float)

    def update(self, names: Sequence[str], positions: Sequence[float]) -> np.ndarray:
        """Take the finite values of the joints named (unknown names are ignored); the joint vector now, rad."""
        for name, value in zip(names, positions):
            i = self._index.get(name)
            if i is not None and math.isfinite(value):
                self.q[i] = value
        return self.q.copy()

    def values(self, names: Sequence[str]) -> dict[str, float]:
        """The last values of the joints named, rad, by name (unknown names are left out)."""
        return {name: float(self.q[self._index[name]]) for name in names if name in self._index}

    def poses(self, q: np.ndarray | None = None) -> dict[str, tuple[tuple[float, ...], tuple[float, ...]]]:
        """Each link's (position xyz (m), orientation wxyz) at `q` (default: the values taken last)."""
        q = self.q if q is None else q
        out: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {}
        for link in self.links:
            matrix = np.asarray(self._kinematics.fk(q, link), dtype=float)
            out[link] = (tuple(float(v) for v in matrix[:3, 3]), wxyz_of(matrix[:3, :3]))
        return out
