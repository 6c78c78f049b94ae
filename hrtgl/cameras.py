"""The camera array (paper Eqs. 1-2, as fixed by the method notes).

All N cameras share the centre camera's orientation. Camera n sits at
``x_n = (n - (N-1)/2) * d`` along the centre camera's right axis and has an
off-axis (sheared) frustum whose zero-parallax plane (ZPP) window, at
distance ``d_h``, is the same in every view. Depth is reversed-Z on [0, 1]
(near -> 1, far -> 0; see gl.set_reversed_z). Matrices are float64 numpy in
the column-vector convention (``clip = P @ V @ world``); pyrr builds the
look-at matrix in its row-vector convention and is transposed once here.
"""
from __future__ import annotations

import math

import numpy as np
import pyrr

from .errors import HrtglError
# the rig's names that hrtgl.cameras held before hrtgl/rig.py, for code that imports them from here
from .rig import (MAX_COORDINATE, MAX_REFS, MAX_TEXTURE_BYTES, MAX_VIEWS, Rig,  # noqa: F401
                  angle_from_spacing, reference_indices, resolve_rig, spacing_from_angle)  # noqa: F401
from .scene import Camera, Scene


def camera_basis(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, right, up) float64 unit vectors of a centre camera: forward towards the
    target, right = forward x up, up re-orthogonalized (every view shares them)."""
    forward = np.subtract(camera.target, camera.position).astype(np.float64)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, camera.up)
    right /= np.linalg.norm(right)
    return forward, right, np.cross(right, forward)


def view_depth(depth, near: float, far: float) -> np.ndarray:
    """View depth z (float64) from reversed-Z window depth, the inverse of the projection's
    depth row (CameraArray.projection); inf where the depth is 0 (nothing was drawn)."""
    with np.errstate(divide="ignore"):
        return np.where(depth > 0, near * far / (depth.astype(np.float64) * (far - near) + near), np.inf)


def guard_pixels(rig: Rig, zpp_width: float, nearest_depth: float) -> int:
    """Guard band (pixels on each side) that lets the references cover their targets.

    Between a target view and the farther of the two references around it, the
    background (infinitely far) shifts by ``gap * spacing`` in ZPP units and a point
    at depth z by that times |1 - d_h / z|; a reference only as wide as its targets
    would miss what shifts in from beyond its edge (the smear or missing occluder at
    the border of wide-baseline views). Capped at half the view width.
    """
    w = rig.view_size[0]
    if rig.views == 1:
        return 0
    refs = np.asarray(rig.ref_views)
    gap = 0
    for v in range(rig.views):
        lo = refs[refs <= v]
        hi = refs[refs >= v]
        around = [r for r in (lo.max() if lo.size else None, hi.min() if hi.size else None) if r is not None]
        gap = max(gap, max(abs(v - r) for r in around))
    factor = max(1.0, abs(1.0 - rig.zero_parallax / max(nearest_depth, 1e-9)))
    shift = gap * rig.spacing * factor * w / zpp_width
    return int(min(math.ceil(shift) + 1, w // 2))


class CameraArray:
    """Per-view matrices and eye positions for a centre camera and a rig."""

    def __init__(self, camera: Camera, rig: Rig, guard: int = 0):
        """``guard``: pixels added on each side of the reference views (see guard_pixels)."""
        self.camera = camera
        self.rig = rig
        self.guard = int(guard)
        self.position = np.asarray(camera.position, dtype=np.float64)
        self.target = np.asarray(camera.target, dtype=np.float64)
        self.forward, self.right, self.up = camera_basis(camera)
        w, h = rig.view_size
        self.aspect = w / h
        self.half_h = rig.zero_parallax * math.tan(math.radians(camera.fov_y) / 2.0)
        self.half_w = self.half_h * self.aspect
        n = rig.views
        self.offsets = (np.arange(n, dtype=np.float64) - (n - 1) / 2.0) * rig.spacing

    @property
    def zpp_width(self) -> float:
        return 2.0 * self.half_w

    @property
    def ref_size(self) -> tuple[int, int]:
        """Size of a reference view: the target size plus the guard band on both sides."""
        w, h = self.rig.view_size
        return (w + 2 * self.guard, h)

    def eye(self, n: int) -> np.ndarray:
        return self.position + self.offsets[n] * self.right

    def view_matrix(self, n: int) -> np.ndarray:
        """World -> camera n (parallel axes; same orientation for every n)."""
        shift = self.offsets[n] * self.right
        m = pyrr.matrix44.create_look_at(self.position + shift, self.target + shift, self.up)
        return np.asarray(m, dtype=np.float64).T

    def projection(self, n: int, guard: int = 0) -> np.ndarray:
        """Sheared frustum sharing the ZPP window; reversed-Z depth on [0, 1]. ``guard``
        widens the window by that many pixels on each side (same pixel size)."""
        near, far, d_h = self.camera.near, self.camera.far, self.rig.zero_parallax
        x = self.offsets[n]
        s = near / d_h
        extra = guard * self.zpp_width / self.rig.view_size[0]
        l, r = (-self.half_w - extra - x) * s, (self.half_w + extra - x) * s
        b, t = -self.half_h * s, self.half_h * s
        p = np.zeros((4, 4))
        p[0, 0] = 2 * near / (r - l)
        p[0, 2] = (r + l) / (r - l)
        p[1, 1] = 2 * near / (t - b)
        p[1, 2] = (t + b) / (t - b)
        p[2, 2] = near / (far - near)
        p[2, 3] = near * far / (far - near)
        p[3, 2] = -1.0
        return p

    def view_projection(self, n: int, guard: int = 0) -> np.ndarray:
        return self.projection(n, guard) @ self.view_matrix(n)

    def project(self, n: int, points) -> tuple[np.ndarray, np.ndarray]:
        """World points (K, 3) -> (pixel xy (K, 2) with y up from the bottom edge, view depth z (K,))."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        clip = np.c_[pts, np.ones(len(pts))] @ self.view_projection(n).T
        ndc = clip[:, :2] / clip[:, 3:4]
        w, h = self.rig.view_size
        px = np.c_[(ndc[:, 0] + 1) * 0.5 * w, (ndc[:, 1] + 1) * 0.5 * h]
        return px, clip[:, 3]

    def disparity_px(self, z, dx):
        """Horizontal image shift (pixels) of a point at depth z between cameras dx apart."""
        return dx * (1.0 - self.rig.zero_parallax / np.asarray(z, dtype=np.float64)) * \
            self.rig.view_size[0] / self.zpp_width

    def view_records(self, views=None, guard: int = 0) -> np.ndarray:
        """(len(views), 20) float32 for the shaders' std430 view buffer: mat4 view_proj
        (column-major), vec4 eye. Default: every view, no guard band."""
        views = range(self.rig.views) if views is None else views
        out = np.zeros((len(views), 20), dtype=np.float32)
        for row, i in enumerate(views):
            out[row, :16] = self.view_projection(i, guard).T.ravel()
            out[row, 16:19] = self.eye(i)
        return out

    def reference_records(self) -> np.ndarray:
        """View records of the references, with the guard band."""
        return self.view_records(self.rig.ref_views, self.guard)

    def reference_ranks(self) -> np.ndarray:
        """(N, M) uint32: for target view v, the rank of reference r (see reference_ranks)."""
        return reference_ranks(self.rig.views, self.rig.ref_views)

    def nearer_reference_baselines(self) -> np.ndarray:
        """(N,) float64: each view's distance from the nearer reference of its pair (rank 0),
        over d_h (the tangent of the angle between them, seen from the ZPP's centre)."""
        nearer = np.asarray(self.rig.ref_views)[np.argmin(self.reference_ranks(), axis=1)]
        return np.abs(self.offsets - self.offsets[nearer]) / self.rig.zero_parallax


def bracketing_refs(views: int, ref_views) -> np.ndarray:
    """(N, 2) int: for each view, the indices of the references that bracket it, nearer first
    (ties: the lower index): the nearest reference at or below the view's index and the nearest
    at or above. The second is -1 where there is only one: at a reference's own view, and
    beyond the outermost references (only with one reference: the others include both ends)."""
    refs = np.asarray(ref_views)
    out = np.full((views, 2), -1, dtype=np.int64)
    for v in range(views):
        below, above = np.flatnonzero(refs <= v), np.flatnonzero(refs >= v)
        pair = sorted({int(i) for i in (below[-1:].tolist() + above[:1].tolist())},
                      key=lambda i: (abs(int(refs[i]) - v), i))
        out[v, :len(pair)] = pair
    return out


def reference_ranks(views: int, ref_views) -> np.ndarray:
    """(N, M) uint32: for target view v, the rank of reference r. The bracketing references
    come first (rank 0: the nearer one, which resolves in the dense keys; rank 1: the other
    one), then the farther ones by distance (ties: the lower index), which the dense stage
    asks only for pixels the bracketing ones leave without a sample. With references spread
    evenly (reference_indices) this is the order by distance."""
    refs = np.asarray(ref_views)
    pairs = bracketing_refs(views, refs)
    ranks = np.zeros((views, len(refs)), dtype=np.uint32)
    for v in range(views):
        first = [int(i) for i in pairs[v] if i >= 0]
        rest = sorted((i for i in range(len(refs)) if i not in first), key=lambda i: (abs(int(refs[i]) - v), i))
        ranks[v, first + rest] = np.arange(len(refs))
    return ranks


def warp_spans(views: int, ref_views) -> np.ndarray:
    """(M, 4) int32 for the dense warp: reference r brackets views [s0, s1) (contiguous), and
    of those it is the nearer bracketing reference for [p0, p1) (contiguous, inside)."""
    pairs = bracketing_refs(views, ref_views)
    out = np.zeros((len(ref_views), 4), dtype=np.int32)
    for r in range(len(ref_views)):
        for col, sel in ((0, (pairs == r).any(axis=1)), (2, pairs[:, 0] == r)):
            idx = np.flatnonzero(sel)
            if idx.size == 0:
                out[r, col:col + 2] = 0
                continue
            assert idx[-1] - idx[0] + 1 == idx.size, (r, idx)
            out[r, col:col + 2] = idx[0], idx[-1] + 1
    return out


def check_in_view(scene: Scene, meshes, cams: "CameraArray", frame: int = 0) -> None:
    """Raise HrtglError when no object can appear in any of the N views at ``frame``.

    Conservative: an object counts as outside a view only when all 8 corners of its
    world-space bounding box lie outside one plane of that view's frustum (near, far,
    left, right, top, bottom); objects that follow a turntable are replaced by the
    box of the ball they sweep, so a scene that turns into view later is not refused.
    Also refuses world coordinates beyond MAX_COORDINATE (float32 shading overflows).
    """
    boxes = []
    for obj, mesh in zip(scene.objects, meshes):
        pos = np.asarray(mesh.positions, dtype=np.float64)
        lo, hi = pos.min(0), pos.max(0)
        corners = np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)])
        m = scene.object_matrix(obj, frame)
        world = corners @ m[:3, :3].T + m[:3, 3]
        if scene.turntable is not None and obj.animated:
            c = np.asarray(scene.turntable.center, dtype=np.float64)
            r = np.linalg.norm(world - c, axis=1).max()
            world = np.array([[c[k] + (-r, r)[i >> k & 1] for k in range(3)] for i in range(8)])
        boxes.append(world)
    pts = np.stack(boxes)                                           # (objects, 8, 3)
    biggest = float(np.abs(pts).max()) if np.isfinite(pts).all() else math.inf
    if biggest > MAX_COORDINATE:
        raise HrtglError(f"{scene.path}: world coordinates of the objects reach {biggest:.3g}; at most "
                         f"{MAX_COORDINATE:g} in magnitude are supported (check translate and scale)")
    vp = np.stack([cams.view_projection(n) for n in range(cams.rig.views)])          # (N, 4, 4)
    clip = np.einsum("nij,opj->nopi", vp, np.concatenate([pts, np.ones(pts.shape[:2] + (1,))], -1))
    x, y, z, w = clip[..., 0], clip[..., 1], clip[..., 2], clip[..., 3]
    # reversed-Z clip space: inside is -w <= x, y <= w and 0 <= z <= w
    outside = ((x < -w).all(-1) | (x > w).all(-1) | (y < -w).all(-1) | (y > w).all(-1)
               | (z < 0).all(-1) | (z > w).all(-1))                # (N, objects)
    if not outside.all():
        return
    cam = scene.camera
    depth = (pts - cams.position) @ cams.forward
    if (depth < cam.near).all():
        where = f"behind the camera (or nearer than near = {cam.near:g})"
    elif (depth > cam.far).all():
        where = f"beyond the far plane (far = {cam.far:g})"
    else:
        where = "outside the field of view"
    raise HrtglError(f"{scene.path}: nothing to render: every object lies {where} in all {cams.rig.views} "
                     f"views at frame {frame}; check [camera] position, target, fov_y, near and far")
