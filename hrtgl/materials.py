"""Materials of mesh files (OBJ/MTL, glTF PBR) as hrtgl's Blinn-Phong, and mesh files as parts.

A mesh file is read as a trimesh scene (``trimesh.load_scene``): every
geometry node of its graph becomes one *part* with its own material, its
vertices and stored normals moved by the node's world transform (trimesh's
4x4 matrices are column-vector, like hrtgl's numpy ones: ``p' = T @ p``).
Normals stored in the file are kept (transformed by the inverse transpose);
missing ones are computed from the triangles (meshes.build_mesh).

Mapping to Blinn-Phong (diffuse kd, specular ks, shininess s):

- OBJ/MTL: ``kd = Kd``, ``ks = Ks``, ``s = Ns``; ``map_Kd`` is the diffuse texture.
- glTF metallic-roughness (base colour b, metallic m, roughness r; glTF's
  defaults m = r = 1 when absent): ``kd = b (1 - m)``,
  ``ks = mix(0.04, b, m)`` (4 % dielectric reflectance, tinted for metals),
  and with the GGX width ``alpha = r^2`` the Blinn-Phong exponent whose lobe
  has the same width, ``s = 2 / alpha^2 - 2`` (the usual Beckmann/Blinn-Phong
  equivalence): r = 1 gives s = 0 (no specular term), r = 0.5 gives 30,
  r = 0.25 gives 510; s is clamped to [MIN_SHININESS, MAX_SHININESS] of
  the scene model, and values under MIN_SHININESS become 0.
  ``baseColorTexture`` is the diffuse texture (it multiplies kd; ks uses the
  factor only); metallic-roughness, normal, occlusion and emissive maps are
  not used.
- Colours are used as stored, like every colour in hrtgl (no sRGB decoding of
  textures, no encoding of linear factors): hrtgl shades in display values.

Which material an object uses: a mesh-file object whose file has materials
uses them, unless its scene TOML table gives ``[objects.material]``, which
then applies to the whole object (and drops the file's textures). Parts
without a material take the TOML's (or the default) material.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .scene import MAX_SHININESS, MIN_SHININESS, Material

DIELECTRIC_F0 = 0.04
MAX_TEXTURE_SIDE = 8192


@dataclass(frozen=True)
class Part:
    """A range of an object's triangles with its own material.
    ``material`` None: the object's own (TOML or default) material; ``texture``: an index
    into the object's textures, or None."""
    first: int          # first triangle
    count: int          # number of triangles
    material: Material | None = None
    texture: int | None = None


def shininess_from_roughness(roughness: float) -> float:
    """Blinn-Phong exponent with the lobe width of GGX alpha = roughness^2: 2 / alpha^2 - 2, clamped."""
    r = min(max(float(roughness), 0.0), 1.0)
    alpha = r * r
    if alpha <= math.sqrt(2.0 / (MAX_SHININESS + 2.0)):
        return MAX_SHININESS
    s = 2.0 / (alpha * alpha) - 2.0
    return 0.0 if s < MIN_SHININESS else min(s, MAX_SHININESS)


def pbr_to_blinn_phong(base, metallic: float | None = None, roughness: float | None = None) -> Material:
    """glTF metallic-roughness factors -> Blinn-Phong (see the module docstring)."""
    b = np.clip(np.asarray(base, dtype=np.float64)[:3], 0.0, 1.0)
    m = 1.0 if metallic is None else min(max(float(metallic), 0.0), 1.0)
    r = 1.0 if roughness is None else float(roughness)
    kd = b * (1.0 - m)
    ks = DIELECTRIC_F0 * (1.0 - m) + b * m
    return Material(diffuse=tuple(float(v) for v in kd), specular=tuple(float(v) for v in ks),
                    shininess=shininess_from_roughness(r))


def mtl_to_blinn_phong(kd, ks, ns) -> Material:
    """OBJ/MTL Kd, Ks, Ns -> Blinn-Phong (Ns clamped to the scene model's range)."""
    ns = float(ns or 0.0)
    ns = 0.0 if ns < MIN_SHININESS else min(ns, MAX_SHININESS)
    clip = lambda c: tuple(float(v) for v in np.clip(np.asarray(c, np.float64)[:3], 0.0, 1.0))  # noqa: E731
    return Material(diffuse=clip(kd), specular=clip(ks), shininess=ns)


def _unit_color(c) -> np.ndarray | None:
    """trimesh keeps colour factors as uint8 RGBA (or floats in [0, 1]); -> float RGB in [0, 1]."""
    if c is None:
        return None
    a = np.asarray(c)
    if a.dtype.kind in "ui" or a.max(initial=0.0) > 1.0:
        a = a.astype(np.float64) / 255.0
    return a.astype(np.float64)[:3]


def _texture_array(image) -> np.ndarray | None:
    """A PIL image -> (H, W, 4) uint8 RGBA, rows top-down (None if absent or unusable)."""
    if image is None:
        return None
    try:
        rgba = np.asarray(image.convert("RGBA"), dtype=np.uint8)
    except Exception:   # a broken embedded image: shade with the factors only
        return None
    if rgba.ndim != 3 or min(rgba.shape[:2]) < 1 or max(rgba.shape[:2]) > MAX_TEXTURE_SIDE:
        return None
    return rgba


def material_of(visual) -> tuple[Material | None, np.ndarray | None]:
    """(Blinn-Phong material or None, diffuse texture (H, W, 4) uint8 or None) of a trimesh visual."""
    mat = getattr(visual, "material", None)
    if mat is None:
        return None, None
    if hasattr(mat, "baseColorFactor") or hasattr(mat, "metallicFactor"):      # glTF PBR
        base = _unit_color(getattr(mat, "baseColorFactor", None))
        material = pbr_to_blinn_phong(base if base is not None else (1.0, 1.0, 1.0),
                                      getattr(mat, "metallicFactor", None), getattr(mat, "roughnessFactor", None))
        return material, _texture_array(getattr(mat, "baseColorTexture", None))
    if hasattr(mat, "diffuse"):                                                 # OBJ/MTL (SimpleMaterial)
        kd = _unit_color(getattr(mat, "diffuse", None))
        ks = _unit_color(getattr(mat, "specular", None))
        material = mtl_to_blinn_phong(kd if kd is not None else (0.8, 0.8, 0.8),
                                      ks if ks is not None else (0.0, 0.0, 0.0), getattr(mat, "glossiness", 0.0))
        return material, _texture_array(getattr(mat, "image", None))
    return None, None


def flatten_scene(scene) -> dict:
    """A trimesh Scene as one object's arrays: positions (V, 3), normals (V, 3) with NaN rows
    where the file stored none, uvs (V, 2) or None, faces (F, 3), parts [(first, count,
    material dict or None, texture index or None)], textures [(H, W, 4) uint8]."""
    positions, normals, uvs, faces, parts, textures = [], [], [], [], [], []
    any_uv = False
    base = 0
    first = 0
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        mesh = scene.geometry.get(name)
        f = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
        v = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
        if len(f) == 0 or len(v) == 0:
            continue   # points, lines, empty nodes: nothing to draw
        t = np.asarray(transform, dtype=np.float64)
        positions.append(v @ t[:3, :3].T + t[:3, 3])
        if "vertex_normals" in mesh._cache:   # stored in the file (trimesh computes them otherwise)
            with np.errstate(all="ignore"):
                n = np.asarray(mesh.vertex_normals, dtype=np.float64) @ np.linalg.inv(t[:3, :3])
        else:
            n = np.full_like(v, np.nan)
        normals.append(n)
        visual = getattr(mesh, "visual", None)
        uv = getattr(visual, "uv", None)
        uv = np.asarray(uv, dtype=np.float64) if uv is not None and len(uv) == len(v) else None
        material, texture = material_of(visual)
        tex_index = None
        if texture is not None and uv is not None:
            tex_index = len(textures)
            textures.append(texture)
        any_uv = any_uv or uv is not None
        uvs.append(uv if uv is not None else np.zeros((len(v), 2)))
        faces.append(f + base)
        parts.append((first, len(f), asdict(material) if material is not None else None, tex_index))
        base += len(v)
        first += len(f)
    if not faces:
        return {"positions": np.zeros((0, 3)), "normals": np.zeros((0, 3)), "uvs": None,
                "faces": np.zeros((0, 3), np.int64), "parts": [], "textures": []}
    return {"positions": np.concatenate(positions), "normals": np.concatenate(normals),
            "uvs": np.concatenate(uvs) if any_uv else None, "faces": np.concatenate(faces),
            "parts": parts, "textures": textures}


def save_flat(flat: dict, out_dir) -> None:
    """Write flatten_scene's result into a folder (the sandboxed parser's way back)."""
    out = Path(out_dir)
    arrays = {k: flat[k] for k in ("positions", "normals", "faces") if flat[k] is not None}
    if flat["uvs"] is not None:
        arrays["uvs"] = flat["uvs"]
    for i, tex in enumerate(flat["textures"]):
        arrays[f"texture{i}"] = tex
    np.savez(out / "mesh.npz", **arrays)
    (out / "parts.json").write_text(json.dumps({"parts": flat["parts"], "textures": len(flat["textures"])}))


def load_flat(out_dir) -> dict:
    """Inverse of save_flat; parts come back as Part objects."""
    out = Path(out_dir)
    meta = json.loads((out / "parts.json").read_text())
    with np.load(out / "mesh.npz") as data:
        flat = {"positions": data["positions"], "normals": data["normals"], "faces": data["faces"],
                "uvs": data["uvs"] if "uvs" in data else None,
                "textures": [data[f"texture{i}"] for i in range(meta["textures"])]}
    flat["parts"] = [to_part(p) for p in meta["parts"]]
    return flat


def to_part(p) -> Part:
    """A flatten_scene part tuple (first, count, material dict or None, texture or None) as a Part."""
    material = None
    if p[2] is not None:
        material = Material(**{k: tuple(v) if isinstance(v, (list, tuple)) else v for k, v in p[2].items()})
    return Part(first=int(p[0]), count=int(p[1]), material=material, texture=None if p[3] is None else int(p[3]))


def remap_parts(parts, keep: np.ndarray) -> tuple:
    """Parts after dropping the triangles where ``keep`` is False (empty parts go)."""
    before = np.concatenate([[0], np.cumsum(keep, dtype=np.int64)])
    out = []
    for part in parts:
        first, count = int(before[part.first]), int(before[part.first + part.count] - before[part.first])
        if count:
            out.append(Part(first=first, count=count, material=part.material, texture=part.texture))
    return tuple(out)
