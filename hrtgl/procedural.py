"""Procedural meshes for the shipped scenes (generated here, never downloaded).

Each generator returns (vertices (V, 3) float64, faces (F, 3) int64,
normals (V, 3) float64 or None for 'compute smooth normals'). Winding need not
agree with the normals: meshes.build_mesh orients faces to the normals.
"""
from __future__ import annotations

import numpy as np


def _grid_faces(rows: int, cols: int, wrap_cols: bool = False, wrap_rows: bool = False) -> np.ndarray:
    """Two triangles per cell of a (rows+1) x (cols+1) vertex grid (or wrapped)."""
    nr = rows if wrap_rows else rows + 1
    nc = cols if wrap_cols else cols + 1
    i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = i * nc + j
    b = i * nc + (j + 1) % nc
    c = ((i + 1) % nr) * nc + j
    d = ((i + 1) % nr) * nc + (j + 1) % nc
    return np.stack([np.stack([a, c, b], -1), np.stack([b, c, d], -1)], axis=2).reshape(-1, 3)


def torus_knot(p=2, q=3, radius=1.0, tube=0.3, segments=128, sides=16):
    """A (p, q) torus knot swept with a circular tube: 2 * segments * sides triangles."""
    t = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)

    def curve(t):
        r = radius * (2 + np.cos(q * t)) / 3
        return np.stack([r * np.cos(p * t), r * np.sin(p * t), -radius * np.sin(q * t) / 3], -1)

    c = curve(t)
    tangent = curve(t + 1e-4) - curve(t - 1e-4)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    # parallel-transport-free frame: project a fixed axis, with a fallback where it is parallel
    ref = np.where(np.abs(tangent[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    n1 = np.cross(tangent, ref)
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(tangent, n1)
    s = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    normals = (np.cos(s)[None, :, None] * n1[:, None, :] + np.sin(s)[None, :, None] * n2[:, None, :])
    verts = c[:, None, :] + tube * normals
    faces = _grid_faces(segments, sides, wrap_cols=True, wrap_rows=True)
    return verts.reshape(-1, 3), faces, normals.reshape(-1, 3)


def bumpy_sphere(radius=1.0, subdivisions=6, bumps=0.08, frequency=5):
    """An icosphere displaced by smooth bumps (sum of sines): 20 * 4**subdivisions triangles."""
    import trimesh
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    v = np.asarray(sphere.vertices, dtype=np.float64)
    f = float(frequency)
    h = (np.sin(f * v[:, 0] + 1.3) * np.sin(f * v[:, 1] + 0.7) * np.sin(f * v[:, 2] + 2.1)
         + 0.5 * np.sin(2 * f * v[:, 1] + 0.4))
    v = v * (radius * (1.0 + bumps * h))[:, None]
    return v, np.asarray(sphere.faces, dtype=np.int64), None


def plane(size=(1.0, 1.0)):
    """A quad in the XZ plane facing +Y, centred at the origin."""
    sx, sz = size[0] / 2, size[1] / 2
    v = np.array([[-sx, 0, -sz], [sx, 0, -sz], [sx, 0, sz], [-sx, 0, sz]], dtype=np.float64)
    f = np.array([[0, 2, 1], [0, 3, 2]], dtype=np.int64)
    return v, f, np.tile([[0.0, 1.0, 0.0]], (4, 1))


def city(blocks=36, block_size=1.0, floors=18, columns=6, seed=1):
    """A blocks x blocks grid of buildings on the XZ plane, centred at the origin.

    Every facade is a floors x columns grid of quads (so the triangle count is
    what a detailed city would have) with a flat normal; roofs are one quad.
    Triangles: blocks**2 * (8 * floors * columns + 2).
    """
    rng = np.random.default_rng(seed)
    nb = blocks * blocks
    gx, gz = np.meshgrid(np.arange(blocks), np.arange(blocks), indexing="ij")
    cx = ((gx.ravel() - (blocks - 1) / 2) * block_size)
    cz = ((gz.ravel() - (blocks - 1) / 2) * block_size)
    half = block_size * rng.uniform(0.28, 0.42, size=(nb, 2))
    height = block_size * rng.gamma(2.0, 0.6, size=nb) + 0.3 * block_size
    # facade grid in local (u along the wall, v up) coordinates
    u = np.linspace(0.0, 1.0, columns + 1)
    w = np.linspace(0.0, 1.0, floors + 1)
    uu, ww = np.meshgrid(u, w, indexing="ij")               # (columns+1, floors+1)
    uu, ww = uu.ravel(), ww.ravel()
    grid = _grid_faces(columns, floors)                      # faces of one facade
    # four walls: (start corner, direction along the wall, outward normal), corners in (x, z) signs
    walls = [((-1, 1), (1, 0), (0, 1)), ((1, 1), (0, -1), (1, 0)),
             ((1, -1), (-1, 0), (0, -1)), ((-1, -1), (0, 1), (-1, 0))]
    verts, faces, normals = [], [], []
    base = 0
    npf = uu.size
    for (sx, sz), (dx, dz), (nx, nz) in walls:
        x0 = cx + sx * half[:, 0]
        z0 = cz + sz * half[:, 1]
        length = np.where(dx != 0, 2 * half[:, 0], 2 * half[:, 1])
        x = x0[:, None] + dx * length[:, None] * uu[None, :]
        z = z0[:, None] + dz * length[:, None] * uu[None, :]
        y = height[:, None] * ww[None, :]
        verts.append(np.stack([x, y, z], -1).reshape(-1, 3))
        normals.append(np.broadcast_to([nx, 0.0, nz], (nb * npf, 3)))
        offs = base + np.arange(nb)[:, None, None] * npf
        faces.append((grid[None] + offs).reshape(-1, 3))
        base += nb * npf
    # roofs
    corners = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], dtype=np.float64)
    rx = cx[:, None] + corners[None, :, 0] * half[:, 0:1]
    rz = cz[:, None] + corners[None, :, 1] * half[:, 1:2]
    ry = np.repeat(height[:, None], 4, axis=1)
    verts.append(np.stack([rx, ry, rz], -1).reshape(-1, 3))
    normals.append(np.broadcast_to([0.0, 1.0, 0.0], (nb * 4, 3)))
    quad = np.array([[0, 2, 1], [0, 3, 2]])
    faces.append((quad[None] + base + 4 * np.arange(nb)[:, None, None]).reshape(-1, 3))
    return np.concatenate(verts), np.concatenate(faces), np.concatenate(normals)


GENERATORS = {"torus_knot": torus_knot, "bumpy_sphere": bumpy_sphere, "plane": plane, "city": city}
