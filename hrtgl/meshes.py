"""Scene objects -> triangle arrays ready for the GPU (positions, normals, indices)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import procedural
from .errors import HrtglError
from .scene import SceneObject

MAX_MESH_BYTES = 1 << 30  # refuse mesh files over 1 GiB before parsing them


@dataclass(frozen=True)
class MeshData:
    positions: np.ndarray   # (V, 3) float32, object space
    normals: np.ndarray     # (V, 3) float32, unit length
    indices: np.ndarray     # (F, 3) uint32

    @property
    def triangles(self) -> int:
        return len(self.indices)


def _trimesh_primitive(kind: str, p: dict):
    import trimesh
    c = trimesh.creation
    if kind == "box":
        return c.box(extents=p["extents"])
    if kind == "icosphere":
        return c.icosphere(subdivisions=p["subdivisions"], radius=p["radius"])
    if kind == "uv_sphere":
        return c.uv_sphere(radius=p["radius"], count=[p["rings"], p["segments"]])
    if kind == "cylinder":
        return c.cylinder(radius=p["radius"], height=p["height"], sections=p["sections"])
    if kind == "capsule":
        return c.capsule(height=p["height"], radius=p["radius"], count=[p["count"], p["count"]])
    if kind == "cone":
        return c.cone(radius=p["radius"], height=p["height"], sections=p["sections"])
    if kind == "torus":
        return c.torus(major_radius=p["major_radius"], minor_radius=p["minor_radius"],
                       major_sections=p["major_sections"], minor_sections=p["minor_sections"])
    raise HrtglError(f"unknown primitive '{kind}'")


def _smooth_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals; vertices with no area get +Y rather than NaN."""
    fn = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    n = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(n, faces[:, k], fn)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 1e-30, n / np.maximum(length, 1e-30), [[0.0, 1.0, 0.0]])


def _orient_to_normals(vertices, faces, normals):
    """Flip faces whose winding disagrees with their vertex normals, so that the shaders'
    gl_FrontFacing (which flips normals seen from behind) agrees with the given normals."""
    fn = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    avg = normals[faces[:, 0]] + normals[faces[:, 1]] + normals[faces[:, 2]]
    flip = np.einsum("ij,ij->i", fn, avg) < 0
    if flip.any():
        faces = faces.copy()
        faces[flip] = faces[flip][:, ::-1]
    return faces


def _split_sharp(mesh, angle_deg: float = 30.0):
    """Unmerge vertices along edges sharper than angle (flat boxes stay flat) using trimesh."""
    import trimesh
    smooth = trimesh.graph.smooth_shade(mesh, angle=np.radians(angle_deg))
    return np.asarray(smooth.vertices), np.asarray(smooth.faces), np.asarray(smooth.vertex_normals)


def _load_file(obj: SceneObject):
    import trimesh
    path = obj.mesh
    if not path.is_file():
        raise HrtglError(f"{path}: mesh file not found (object '{obj.name}')")
    size = path.stat().st_size
    if size == 0:
        raise HrtglError(f"{path}: mesh file is empty (object '{obj.name}')")
    if size > MAX_MESH_BYTES:
        raise HrtglError(f"{path}: mesh file is {size / 2**30:.1f} GiB, over the 1 GiB limit")
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except PermissionError:
        raise HrtglError(f"{path}: mesh file is not readable (permission denied)") from None
    except Exception as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise HrtglError(f"{path}: cannot read mesh: {msg}") from None
    if not hasattr(mesh, "faces") or len(getattr(mesh, "faces", [])) == 0:
        raise HrtglError(f"{path}: mesh has no triangles (object '{obj.name}')")
    return mesh


def build_mesh(obj: SceneObject) -> MeshData:
    """Triangles for one scene object, in object space."""
    params = dict(obj.params)
    normals = None
    if obj.primitive in procedural.GENERATORS:
        vertices, faces, normals = procedural.GENERATORS[obj.primitive](**params)
    else:
        mesh = _trimesh_primitive(obj.primitive, params) if obj.primitive else _load_file(obj)
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        if not np.all(np.isfinite(vertices)):
            bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
            raise HrtglError(f"{obj.mesh or obj.name}: {bad} vertices are NaN or infinite (object '{obj.name}')")
        if obj.primitive in ("box", "cylinder", "cone"):
            vertices, faces, normals = _split_sharp(mesh)
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0 or faces.min() < 0 or faces.max() >= len(vertices):
        raise HrtglError(f"{obj.mesh or obj.name}: faces index outside the vertex list (object '{obj.name}')")
    # degenerate (zero-area) triangles draw nothing; drop them so normals stay defined
    area2 = np.linalg.norm(np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                                    vertices[faces[:, 2]] - vertices[faces[:, 0]]), axis=1)
    faces = faces[area2 > 0]
    if len(faces) == 0:
        raise HrtglError(f"{obj.mesh or obj.name}: every triangle is degenerate (zero area) (object '{obj.name}')")
    if normals is None:
        normals = _smooth_normals(vertices, faces)
    else:
        normals = np.asarray(normals, dtype=np.float64)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        bad = ~(np.isfinite(length[:, 0]) & (length[:, 0] > 1e-12))
        normals = np.where(bad[:, None], _smooth_normals(vertices, faces), normals / np.maximum(length, 1e-12))
        faces = _orient_to_normals(vertices, faces, normals)
    return MeshData(positions=vertices.astype(np.float32), normals=normals.astype(np.float32),
                    indices=faces.astype(np.uint32))
