"""Scene objects -> triangle arrays ready for the GPU (positions, normals, indices).

Mesh files are read as trimesh scenes: graph transforms applied, stored normals
kept, and each geometry's material as a part (hrtgl/materials.py)."""
from __future__ import annotations

import io
import json
import os
import signal
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import procedural
from .errors import HrtglError
from .infile import check_file, read_file
from .scene import SceneObject

# Limits on untrusted mesh files. A file is parsed in a forked child process with
# an address-space limit (RLIMIT_AS) and a wall-clock timeout, so a malformed or
# hostile file ends in a one-line error instead of exhausting memory or hanging.
MAX_MESH_BYTES = 1 << 30           # refuse mesh files over 1 GiB before parsing them
MAX_MESH_TRIANGLES = 50_000_000    # and meshes of more triangles after parsing
MESH_MEMORY_BASE = 2 << 30         # parser memory: 2 GiB + 16 bytes per byte of file ...
MESH_MEMORY_PER_BYTE = 16
MESH_SECONDS_BASE = 60.0           # parser time: 60 s + 1 s per MiB of file
MESH_SECONDS_PER_MIB = 1.0
MAX_COORDINATE = 1e18              # |vertex coordinate| (float32 and matrix products stay finite)


@dataclass(frozen=True)
class MeshData:
    positions: np.ndarray   # (V, 3) float32, object space
    normals: np.ndarray     # (V, 3) float32, unit length
    indices: np.ndarray     # (F, 3) uint32
    uvs: np.ndarray | None = None    # (V, 2) float32 texture coordinates (mesh files with textures)
    parts: tuple = ()                # materials.Part ranges of a mesh file with materials; () = one part
    textures: tuple = ()             # (H, W, 4) uint8 base-colour images the parts index
    warnings: tuple = ()             # one line each: what is wrong with the file but still renders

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


def _parse_child(path: str, out_dir: str, memory: int) -> None:
    """In the forked child: limit the address space, parse with trimesh, save the arrays."""
    import resource
    try:
        with open("/proc/self/statm") as f:   # the parent's mappings (GL, Python) count too
            used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        used = 0
    resource.setrlimit(resource.RLIMIT_AS, (used + memory, used + memory))
    from .materials import save_flat
    flat = _checked_parse(path)
    if len(flat["faces"]) > MAX_MESH_TRIANGLES:
        raise _TooMany(len(flat["faces"]))
    save_flat(flat, out_dir)
    with open(os.path.join(out_dir, "warnings.json"), "w") as f:
        json.dump(flat["warnings"], f)


def _checked_parse(path: str) -> dict:
    """The file checked (meshcheck.check_file), parsed by trimesh and flattened, with the
    checker's warnings (and one for an OBJ's cut-off last line, which is left out)."""
    import trimesh
    from .materials import flatten_scene
    from .meshcheck import MeshFileError, check_file
    text, cut, warnings = check_file(path)
    if text is None:
        scene = trimesh.load(path, force="scene", process=False)
    else:
        scene = trimesh.load(io.BytesIO(text), file_type="obj", resolver=trimesh.resolvers.FilePathResolver(path),
                             force="scene", process=False)
    flat = flatten_scene(scene)
    if cut is not None:
        where = (f"the file ends mid-line, in line {cut['line']:,} ({cut['text']}): truncated?" if cut["left_out"] else
                 f"the file ends without a newline, in line {cut['line']:,} ({cut['text']}): truncated?")
        if len(flat["faces"]) == 0:
            raise MeshFileError(f"{where} no face comes before it")
        what = "that line is left out, and the" if cut["left_out"] else "the"
        count = len(flat["faces"])
        read = f"{count:,} triangles read are" if count != 1 else "1 triangle read is"
        warnings.append(("truncated", f"{path}: {where} {what} {read} rendered"))
    flat["warnings"] = [list(w) for w in warnings]
    return flat


class _TooMany(Exception):
    pass


def _child_message(exc: BaseException, memory: int) -> str:
    if isinstance(exc, MemoryError):
        return f"parsing needs more than the {memory / 2**20:.0f} MiB memory limit"
    if isinstance(exc, _TooMany):
        return f"{exc.args[0]:,} triangles, at most {MAX_MESH_TRIANGLES:,} are supported"
    from .meshcheck import MeshFileError
    if isinstance(exc, MeshFileError):
        return str(exc)
    if isinstance(exc, ModuleNotFoundError):
        if exc.name in ("charset_normalizer", "chardet"):   # trimesh guesses the encoding of non-UTF-8 text
            return "cannot read mesh: the file is neither a binary mesh nor UTF-8 text"
        return f"cannot read mesh: trimesh needs the Python module '{exc.name}' for this file"
    text = str(exc).strip()
    return "cannot read mesh: " + (text.splitlines()[0] if text else type(exc).__name__)


def parse_mesh_file(path, memory: int | None = None, seconds: float | None = None):
    """(vertices (V, 3) float64, faces (F, 3) int64) of a mesh file (see parse_mesh_parts)."""
    flat = parse_mesh_parts(path, memory, seconds)
    return flat["positions"], flat["faces"]


def parse_mesh_parts(path, memory: int | None = None, seconds: float | None = None) -> dict:
    """A mesh file's scene flattened (materials.flatten_scene: positions, normals with NaN rows
    where none were stored, uvs, faces, parts, textures; and warnings, one line each: see
    hrtgl/meshcheck.py), checked and parsed by trimesh in a forked child bounded in memory
    (RLIMIT_AS) and time (killed after ``seconds``).
    Raises HrtglError naming the file for anything that goes wrong."""
    from .materials import load_flat, to_part
    path = Path(path)
    size = path.stat().st_size
    memory = memory if memory is not None else MESH_MEMORY_BASE + MESH_MEMORY_PER_BYTE * size
    seconds = seconds if seconds is not None else MESH_SECONDS_BASE + MESH_SECONDS_PER_MIB * size / 2**20
    import trimesh  # noqa: F401  (imported once here, not in every child)
    if not hasattr(os, "fork"):   # no fork (not POSIX): parse in this process, file-size limit only
        try:
            flat = _checked_parse(str(path))
        except Exception as exc:
            raise HrtglError(f"{path}: {_child_message(exc, memory)}") from None
        flat["parts"] = [to_part(p) for p in flat["parts"]]
        return flat
    with tempfile.TemporaryDirectory(prefix="hrtgl-mesh-") as tmp:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)   # fork() with threads (Python >= 3.12)
            pid = os.fork()
        if pid == 0:   # child: never returns
            code = 0
            try:
                _parse_child(str(path), tmp, memory)
            except BaseException as exc:  # everything, reported to the parent as one line
                code = 3
                try:
                    with open(os.path.join(tmp, "error.txt"), "w") as f:
                        f.write(_child_message(exc, memory))
                except BaseException:
                    pass
            os._exit(code)
        deadline = time.monotonic() + seconds
        pause = 0.001
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                raise HrtglError(f"{path}: parsing the mesh took longer than the {seconds:g} s limit "
                                 "(malformed or too large?)")
            time.sleep(pause)
            pause = min(pause * 2, 0.05)
        if os.WIFSIGNALED(status):
            sig = os.WTERMSIG(status)
            raise HrtglError(f"{path}: the mesh parser was killed by signal {sig} "
                             f"({signal.Signals(sig).name}); the file is malformed or too large")
        err = Path(tmp) / "error.txt"
        if os.WEXITSTATUS(status) != 0:
            text = err.read_text() if err.exists() else f"the mesh parser failed (exit status {os.WEXITSTATUS(status)})"
            raise HrtglError(f"{path}: {text}")
        flat = load_flat(tmp)
        flat["warnings"] = json.loads((Path(tmp) / "warnings.json").read_text())
        return flat


def _load_file(obj: SceneObject):
    """The object's mesh file flattened (parse_mesh_parts), with the file checked before parsing."""
    path = obj.mesh
    size = check_file(path, "mesh", f" (object '{obj.name}')")
    if size == 0:
        raise HrtglError(f"{path}: mesh file is empty (object '{obj.name}')")
    if size > MAX_MESH_BYTES:
        raise HrtglError(f"{path}: mesh file is {size:,} bytes, over the {MAX_MESH_BYTES:,}-byte limit "
                         f"(object '{obj.name}')")
    read_file(path, "mesh", 1)   # readable, before a parser process opens it
    flat = parse_mesh_parts(path)
    if len(flat["faces"]) == 0:
        raise HrtglError(f"{path}: mesh has no triangles (object '{obj.name}')")
    return flat


def build_mesh(obj: SceneObject) -> MeshData:
    """Triangles for one scene object, in object space."""
    params = dict(obj.params)
    normals = None
    flat = None
    if obj.primitive in procedural.GENERATORS:
        vertices, faces, normals = procedural.GENERATORS[obj.primitive](**params)
    else:
        if obj.primitive:
            mesh = _trimesh_primitive(obj.primitive, params)
            vertices = np.asarray(mesh.vertices, dtype=np.float64)
            faces = np.asarray(mesh.faces, dtype=np.int64)
            if obj.primitive in ("box", "cylinder", "cone"):
                vertices, faces, normals = _split_sharp(mesh)
        else:
            flat = _load_file(obj)
            vertices, faces, normals = flat["positions"], flat["faces"], flat["normals"]
            if np.isnan(normals).all():
                normals = None   # none stored in the file: computed below, as for any mesh
        if not np.all(np.isfinite(vertices)):
            bad = int(np.count_nonzero(~np.isfinite(vertices).all(axis=1)))
            raise HrtglError(f"{obj.mesh or obj.name}: {bad} vertices are NaN or infinite (object '{obj.name}')")
        if np.abs(vertices).max(initial=0.0) > MAX_COORDINATE:
            raise HrtglError(f"{obj.mesh or obj.name}: vertex coordinates up to {np.abs(vertices).max():.3g}; "
                             f"at most {MAX_COORDINATE:g} in magnitude are supported (object '{obj.name}')")
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0 or faces.min() < 0 or faces.max() >= len(vertices):
        raise HrtglError(f"{obj.mesh or obj.name}: faces index outside the vertex list (object '{obj.name}')")
    # degenerate (zero-area) triangles draw nothing; drop them so normals stay defined
    area2 = np.linalg.norm(np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                                    vertices[faces[:, 2]] - vertices[faces[:, 0]]), axis=1)
    keep = area2 > 0
    faces = faces[keep]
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
    extra = {}
    if flat is not None and any(p.material is not None or p.texture is not None for p in flat["parts"]):
        from .materials import remap_parts
        parts = remap_parts(flat["parts"], keep)
        textured = flat["uvs"] is not None and any(p.texture is not None for p in parts)
        extra = {"parts": parts, "textures": tuple(flat["textures"]) if textured else (),
                 "uvs": np.asarray(flat["uvs"], np.float32) if textured else None}
    if flat is not None and flat.get("warnings"):   # the scene's own material replaces the file's
        extra["warnings"] = tuple(text for kind, text in flat["warnings"]
                                  if not (kind == "material" and obj.material_given))
    return MeshData(positions=vertices.astype(np.float32), normals=normals.astype(np.float32),
                    indices=faces.astype(np.uint32), **extra)
