"""Warnings before a known failure, from the scene, the rig and the meshes alone (no GL).

``check`` returns one plain line per warning; ``hrtgl render``, ``compare``,
``batch`` and ``play`` print each on stderr before rendering (``--quiet`` keeps
them off stderr) and record the list (``warnings`` in render.json, compare's
``--json`` and batch.json). Two checks:

- **references too far apart for the nearest geometry.** A point at depth z moves
  ``g d |1 - d_h / z| W / w_zpp`` pixels between neighbouring references ``g`` views
  apart (d: the camera spacing, W: the view width, w_zpp: the zero-parallax
  window's width). Past one view width, nothing at that depth lies in the frames
  of both references around a view, and the views between them see what neither
  holds: the dense stage warps each view from those two (measured on the knot,
  camera moved in with d_h kept: HRT's worst view 38 dB at 0.55 view widths,
  33 at 0.96, 24.5 at 1.7; the camera inside the knot's tube, 15 to 18 widths:
  2.9 to 9.1 dB). The depth is the nearest point of the scene's triangles inside
  the union of the N view frusta (exact: triangles are clipped to it), over up
  to 8 frames of the animation.
  When it fires, the warning also says whether the camera is inside a closed
  mesh (the extreme case, and then the thing to change): an eye (the centre
  camera, the first or the last) inside an object's bounding box and on the
  inside of its surface along three rays (odd crossings on each). Inside a
  closed mesh whose surface stays far enough (a room) is no failure, and is
  not warned of.
- **depth far outside the display's comfortable range.** Comfortable is at most
  one view pixel between neighbouring views (``hrtgl/fit.py``, ``--fit``); a
  point at depth z moves ``d |1 - d_h / z| W / w_zpp`` pixels. The warning fires
  past ``MAX_VIEW_SHIFT`` pixels, 16 times that: more than an order of magnitude
  beyond what the display shows as one point. The shipped scenes reach at most
  12 pixels on the 256-pixel test views and 13.6 on the 8K profile's 1024-pixel
  views (the city), except deep.toml there, whose thin poles 1.96 units from
  the eye (d_h = 6) move 20.3 pixels and warn; a scale or placement mistake
  (a model in millimetres, the camera in the model) reaches hundreds, which
  ``--fit`` repairs.

Mesh files add their own warnings (``MeshData.warnings``: an OBJ cut off mid-line).
"""
from __future__ import annotations

import math

import numpy as np

from .cameras import CameraArray, Rig
from .fit import MAX_SAMPLED_FRAMES, comfortable_range
from .scene import Scene

MAX_REF_SHIFT = 1.0      # view widths a point may move between neighbouring references
MAX_VIEW_SHIFT = 16.0    # view pixels between neighbouring views: 16x the comfortable 1 pixel (fit.py)
_CHUNK = 65536           # triangles clipped at a time (bounded memory on million-triangle scenes)


def check(scene: Scene, display, rig: Rig, meshes, frames=range(1)) -> list[str]:
    """The warnings for rendering ``frames`` of ``scene`` with ``rig``: one line each, [] when none.
    ``meshes``: the scene objects' MeshData (meshes.build_mesh), in order."""
    out = [w for mesh in meshes for w in getattr(mesh, "warnings", ())]
    if rig.views < 2 or rig.spacing <= 0.0:
        return out   # one view, or no parallax between views: nothing to warp, nothing to fuse
    cams = CameraArray(scene.camera, rig)
    sampled = sample_frames(scene, frames)
    depth = frustum_depth_range(scene, meshes, cams, sampled)
    if depth is None:
        return out
    z_near, z_far = depth
    d_h, w = rig.zero_parallax, rig.view_size[0]
    per_unit = w / cams.zpp_width

    def shift(z):   # pixels a point at depth z moves between neighbouring views
        return rig.spacing * abs(1.0 - d_h / z) * per_unit
    gap = reference_gap(rig)
    moved = gap * shift(z_near)
    if moved > MAX_REF_SHIFT * w:
        # inside a closed mesh is the extreme case, and then it is what to change (a room the camera
        # stands in, walls far enough, is no failure, so alone it is not warned of)
        inside = camera_inside(scene, meshes, cams, sampled)
        where = (f"the camera is inside {', '.join(repr(n) for n in inside)} (a closed mesh): " if inside else "")
        fix = ("move [camera] position out of it" if inside else "move the camera back") + \
            ", or use more references (--refs) or a narrower --viewing-angle"
        out.append(f"{where}geometry at depth {z_near:.3g} (d_h = {d_h:.3g}) moves {moved:,.0f} pixels between "
                   f"neighbouring references ({gap} views apart), more than the {w}-pixel view width: the references "
                   f"cannot see what the views between them see (expect wrong views between them); {fix}")
    worst = max(shift(z_near), shift(z_far))
    if worst > MAX_VIEW_SHIFT:
        q = cams.zpp_width / (rig.spacing * w)
        lo, hi = comfortable_range(d_h, q)
        far = "no far limit" if math.isinf(hi) else f"{hi:.3g}"
        out.append(f"the scene's depth {z_near:.3g} .. {z_far:.3g} moves up to {worst:,.0f} view pixels between "
                   f"neighbouring views, {worst:,.0f} times the display's comfortable 1 pixel (depth {lo:.3g} .. {far} "
                   f"at d_h = {d_h:.3g}): far outside its comfortable range; --fit puts the zero-parallax plane at "
                   "the scene's centre and scales the scene into it")
    return out


def reference_gap(rig: Rig) -> int:
    """Views between neighbouring references (one reference: from it to the farthest view)."""
    refs = rig.ref_views
    if len(refs) == 1:
        return max(refs[0], rig.views - 1 - refs[0])
    return int(np.diff(refs).max())


def sample_frames(scene: Scene, frames) -> list[int]:
    """Up to MAX_SAMPLED_FRAMES of ``frames`` spread over them (only the first without a turntable)."""
    frames = list(frames) or [0]
    if scene.turntable is None:
        return frames[:1]
    idx = np.unique(np.linspace(0, len(frames) - 1, min(len(frames), MAX_SAMPLED_FRAMES)).round().astype(int))
    return [frames[i] for i in idx]


def _camera_transform(cams: CameraArray, scene: Scene, obj, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """(R (3, 3), t (3,)): object space at ``frame`` -> the centre camera's space (x right, y up, z depth)."""
    m = scene.object_matrix(obj, frame)
    axes = np.stack([cams.right, cams.up, cams.forward])
    return axes @ m[:3, :3], axes @ (m[:3, 3] - cams.position)


def union_pieces(cams: CameraArray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The union of the N view frusta (camera space: x right, y up, z depth), as at most two
    convex pieces, each (planes (6, 3) unit normals, offsets (6,), corners (8, 3)) with inside
    where ``normal . p <= offset``. Every view shares the zero-parallax window at d_h, so in
    front of it the first and last eyes bound the union's sides, behind it the last and the first;
    between them it is a superset (views this far apart may leave gaps near the camera)."""
    cam, d_h = cams.camera, cams.rig.zero_parallax
    x0, x1 = float(cams.offsets[0]), float(cams.offsets[-1])
    hw, hh = cams.half_w, cams.half_h
    bands = [(cam.near, min(d_h, cam.far), x0, x1)]
    if cam.far > d_h:
        bands.append((d_h, cam.far, x1, x0))
    pieces = []
    for z0, z1, left_eye, right_eye in bands:
        bl, br, by = (-hw - left_eye) / d_h, (hw - right_eye) / d_h, hh / d_h
        planes = np.array([[-1.0, 0.0, bl], [1.0, 0.0, -br], [0.0, 1.0, -by], [0.0, -1.0, -by],
                           [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
        offsets = np.array([-left_eye, right_eye, 0.0, 0.0, -z0, z1])
        norm = np.linalg.norm(planes, axis=1)
        corners = np.array([[(left_eye + bl * z) if sx == 0 else (right_eye + br * z), sy * by * z, z]
                            for z in (z0, z1) for sx in (0, 1) for sy in (-1, 1)])
        pieces.append((planes / norm[:, None], offsets / norm, corners))
    return pieces


# the 12 edges of a piece's corners (index = 4 * (z side) + 2 * (x side) + (y side))
_BOX_EDGES = np.array([(a, a ^ bit) for a in range(8) for bit in (1, 2, 4) if a < a ^ bit])


def frustum_depth_range(scene: Scene, meshes, cams: CameraArray, frames=(0,)) -> tuple[float, float] | None:
    """(nearest, farthest) depth of the scene's triangles inside the union of the view frusta
    over ``frames`` (the exact extremes of the clipped triangles, occlusion ignored), or None
    if none is inside."""
    pieces = union_pieces(cams)
    planes = np.concatenate([p[0] for p in pieces])              # (6 per piece, 3)
    offsets = np.concatenate([p[1] for p in pieces])
    tol = 1e-9 * max(cams.camera.far, 1.0)
    lo, hi = math.inf, -math.inf
    posed = []
    for obj, mesh in zip(scene.objects, meshes):
        positions = np.asarray(mesh.positions, np.float64)
        faces = np.asarray(mesh.indices, np.int64)
        for frame in frames:
            rot, move = _camera_transform(cams, scene, obj, frame)
            # each plane's signed distance, and the depth, of every vertex: one product
            lin = np.concatenate([planes @ rot, rot[2:3]])
            const = np.concatenate([planes @ move - offsets, move[2:3]])
            z = np.empty(len(positions))
            for start in range(0, len(positions), 16 * _CHUNK):   # (bounded memory)
                # (einsum: numpy's matmul of a (V, 3) by a (3, 13) is 4x slower here)
                s = np.einsum("vk,jk->vj", positions[start:start + 16 * _CHUNK], lin) + const   # (V, 6 per piece + 1)
                z[start:start + len(s)] = s[:, -1]
                inside = ~(s[:, :-1] > tol).reshape(len(s), len(pieces), 6).any(-1).all(1)
                if inside.any():   # the vertices inside first: most triangles then lie within (lo, hi)
                    lo, hi = min(lo, float(s[inside, -1].min())), max(hi, float(s[inside, -1].max()))
            posed.append((positions, faces, rot, move, z))
    for positions, faces, rot, move, z in posed:   # then the triangles a piece cuts that reach beyond
        z0, z1, z2 = z[faces[:, 0]], z[faces[:, 1]], z[faces[:, 2]]
        reach = (np.minimum(np.minimum(z0, z1), z2) < lo) | (np.maximum(np.maximum(z0, z1), z2) > hi)
        for f in np.array_split(faces[reach], max(1, int(reach.sum()) // _CHUNK + 1)):
            if len(f):
                tri = positions[f] @ rot.T + move
                for piece_planes, piece_offsets, corners in pieces:
                    lo, hi = _clipped_depths(tri, piece_planes, piece_offsets, corners, tol, lo, hi)
    return None if lo > hi else (lo, hi)


def _clipped_depths(tri, planes, offsets, corners, tol, lo, hi):
    """(lo, hi) widened to the min and max depth (z) over the parts of triangles ``tri``
    (F, 3, 3) inside one convex piece. A linear function's extremes over a convex polygon lie
    at its corners, and the corners of triangle-and-piece are triangle corners inside the
    piece, triangle edges crossing a plane, and piece edges crossing the triangle."""
    s = tri @ planes.T - offsets                                 # (F, 3, 6): > 0 outside
    cut = ~(s > tol).all(axis=1).any(axis=1) & ~(s <= tol).all(axis=(1, 2))
    zs = []
    if cut.any():
        t3, s3 = tri[cut], s[cut]
        cands = [t3]                                             # corners
        for i, j in ((0, 1), (1, 2), (2, 0)):                    # edges crossing each plane
            si, sj = s3[:, i, :], s3[:, j, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where((si > 0) != (sj > 0), si / (si - sj), np.nan)
            cands.append(t3[:, i, None, :] + t[..., None] * (t3[:, j, None, :] - t3[:, i, None, :]))
        q0, q1 = corners[_BOX_EDGES[:, 0]], corners[_BOX_EDGES[:, 1]]      # piece edges through the triangle
        a, b, c = t3[:, 0], t3[:, 1], t3[:, 2]
        n = np.cross(b - a, c - a)                               # (F, 3)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.einsum("fk,fk->f", n, a)[:, None] - n @ q0.T   # (F, 12)
            t = t / (n @ (q1 - q0).T)
            p = q0[None] + t[..., None] * (q1 - q0)[None]        # (F, 12, 3)
            area = np.einsum("fk,fk->f", n, n)[:, None]
            inside_tri = np.ones(t.shape, bool)
            for u, v in ((a, b), (b, c), (c, a)):                # same side of each edge as the triangle
                inside_tri &= np.einsum("fek,fk->fe", np.cross((v - u)[:, None, :], p - u[:, None, :]), n) \
                    >= -1e-12 * area
        p[~((t >= 0) & (t <= 1) & inside_tri)] = np.nan
        cands.append(p)
        pts = np.concatenate(cands, axis=1)                      # (F', K, 3)
        ok = np.isfinite(pts).all(-1) & ((pts @ planes.T - offsets) <= tol * 10).all(-1)
        zs = pts[..., 2][ok]
    if len(zs):
        lo, hi = min(lo, float(zs.min())), max(hi, float(zs.max()))
    return lo, hi


# three directions no mesh axis or diagonal lies along (so a ray rarely grazes an edge)
_RAY_DIRS = np.array([[0.5773, 0.5774, 0.5775], [-0.8017, 0.5345, 0.2673], [0.1826, -0.3651, 0.9129]])


def camera_inside(scene: Scene, meshes, cams: CameraArray, frames=(0,)) -> list[str]:
    """Names of objects with an eye (centre, first, last) inside their closed surface at one of ``frames``."""
    eyes = np.array([cams.position, cams.eye(0), cams.eye(cams.rig.views - 1)])
    found = []
    for obj, mesh in zip(scene.objects, meshes):
        positions = np.asarray(mesh.positions, np.float64)
        lo, hi = positions.min(0), positions.max(0)
        for frame in frames:
            m = np.linalg.inv(scene.object_matrix(obj, frame))   # the eyes in object space
            local = eyes @ m[:3, :3].T + m[:3, 3]
            near = [e for e in local if ((e >= lo) & (e <= hi)).all()]
            if near and any(point_inside(positions[np.asarray(mesh.indices, np.int64)], e) for e in near):
                found.append(obj.name)
                break
    return found


def point_inside(tri: np.ndarray, point) -> bool:
    """Whether ``point`` lies inside the closed surface of triangles ``tri`` (F, 3, 3): an odd
    number of crossings along each of three rays (an open surface rarely gives three odd counts)."""
    p = np.asarray(point, np.float64)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    s = p - tri[:, 0]
    for d in _RAY_DIRS:                                          # Moller-Trumbore, every triangle at once
        h = np.cross(d, e2)
        det = np.einsum("fk,fk->f", e1, h)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            u = np.einsum("fk,fk->f", s, h) * inv
            qv = np.cross(s, e1)
            v = (qv @ d) * inv
            t = np.einsum("fk,fk->f", e2, qv) * inv
        hits = (np.abs(det) > 1e-300) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        if int(np.count_nonzero(hits)) % 2 == 0:
            return False
    return True
