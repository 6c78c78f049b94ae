"""``--fit``: the zero-parallax plane at the scene's centre, the scene scaled into the display's
comfortable depth range.

The comfortable depth range is where a point moves by at most one view pixel
between neighbouring views (the display then shows it without visible steps
between views; beyond it, neighbouring views disagree by more than the lens
can blend and the point blurs or doubles). For the rig's spacing d, view width
W and zero-parallax window width w_zpp at distance d_h, a point at depth z moves
``d (1 - d_h / z) W / w_zpp`` pixels, so the range is

    d_h / (1 + q)  <=  z  <=  d_h / (1 - q)      (no far limit when q >= 1),   q = w_zpp / (d W)

``fit_scene`` puts d_h at the depth of the scene's bounding-sphere centre (over
the animation: the sphere holds the objects at up to 8 frames spread over it)
and scales the whole scene uniformly about that centre (objects, lights, the
turntable centre; the camera stays) so that the sphere fits the range, and the
camera's near and far planes. A scene that already fits is enlarged to fill it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import HrtglError
from .scene import Scene

MAX_SAMPLED_FRAMES = 8


@dataclass(frozen=True)
class Fit:
    """What --fit did: scale about ``center``; the zero-parallax distance; the comfortable range."""
    scale: float
    center: tuple[float, float, float]
    zero_parallax: float
    radius: float            # the bounding sphere's radius after scaling
    near_limit: float        # comfortable depth range
    far_limit: float

    def describe(self) -> str:
        far = "no far limit" if math.isinf(self.far_limit) else f"{self.far_limit:.4g}"
        return (f"fit: zero-parallax plane at the scene's centre, d_h = {self.zero_parallax:.4g}; scene scaled by "
                f"{self.scale:.4g} about ({', '.join(f'{v:.3g}' for v in self.center)}) to a sphere of radius "
                f"{self.radius:.4g} within the comfortable depth {self.near_limit:.4g} .. {far} "
                "(at most 1 view pixel between neighbouring views)")


def bounding_sphere(scene: Scene, meshes) -> tuple[np.ndarray, float]:
    """(centre, radius) holding every vertex at up to MAX_SAMPLED_FRAMES frames of the animation."""
    frames = np.unique(np.linspace(0, max(scene.frames - 1, 0), min(scene.frames, MAX_SAMPLED_FRAMES)).round())
    if scene.turntable is None:
        frames = np.array([0.0])
    pts = []
    for frame in frames.astype(int):
        for obj, mesh in zip(scene.objects, meshes):
            m = scene.object_matrix(obj, int(frame))
            pts.append(np.asarray(mesh.positions, np.float64) @ m[:3, :3].T + m[:3, 3])
    pts = np.concatenate(pts)
    center = (pts.min(0) + pts.max(0)) / 2.0
    radius = float(np.sqrt(((pts - center) ** 2).sum(1).max()))
    return center, radius


def comfortable_range(zero_parallax: float, q: float) -> tuple[float, float]:
    return zero_parallax / (1.0 + q), (zero_parallax / (1.0 - q) if q < 1.0 else math.inf)


def _scaled(scene: Scene, s: float, c: np.ndarray, zero_parallax: float) -> Scene:
    def about(p):
        return tuple(float(v) for v in c + s * (np.asarray(p, np.float64) - c))
    objects = tuple(replace(o, translate=about(o.translate), scale=tuple(float(v) * s for v in o.scale))
                    for o in scene.objects)
    lights = tuple(replace(light, position=about(light.position)) for light in scene.lights)
    turntable = scene.turntable
    if turntable is not None:
        turntable = replace(turntable, center=about(turntable.center))
    return replace(scene, objects=objects, lights=lights, turntable=turntable,
                   rig=replace(scene.rig, zero_parallax=float(zero_parallax)))


def fit_scene(scene: Scene, display, meshes=None, **rig_overrides) -> tuple[Scene, Fit]:
    """The scene with d_h at its centre and scaled into the comfortable depth range (see the
    module docstring). ``rig_overrides``: views, view_size, viewing_angle, spacing, refs as for
    resolve_rig (zero_parallax is what --fit sets, so it may not be given)."""
    from .cameras import CameraArray, camera_basis
    from .rig import resolve_rig
    if rig_overrides.get("zero_parallax") is not None:
        raise HrtglError("--fit sets the zero-parallax distance: give either --fit or --zero-parallax")
    rig_overrides.pop("zero_parallax", None)
    if meshes is None:
        from .meshes import build_mesh
        meshes = [build_mesh(o) for o in scene.objects]
    cam = scene.camera
    center, radius = bounding_sphere(scene, meshes)
    forward = camera_basis(cam)[0]
    depth = float(forward @ (center - np.asarray(cam.position, np.float64)))
    if not depth > cam.near:
        raise HrtglError(f"{scene.path}: --fit: the scene's centre is at depth {depth:.4g}, not beyond the camera's "
                         f"near plane ({cam.near:g}); point the camera at the scene")
    rig = resolve_rig(replace(scene, rig=replace(scene.rig, zero_parallax=None)), display,
                      zero_parallax=depth, **rig_overrides)
    cams = CameraArray(cam, rig)
    q = math.inf if rig.spacing <= 0 else cams.zpp_width / (rig.spacing * rig.view_size[0])
    lo, hi = comfortable_range(depth, q) if math.isfinite(q) else (0.0, math.inf)
    lo, hi = max(lo, cam.near), min(hi, cam.far)
    if radius <= 0 or not math.isfinite(q):
        s = 1.0   # a point, or no parallax between views (one view, angle 0): nothing to fit to
    else:
        s = min(depth - lo, hi - depth) / radius
    if not (math.isfinite(s) and s > 0):
        raise HrtglError(f"{scene.path}: --fit: no room between the near plane {cam.near:g} and the scene's centre "
                         f"at depth {depth:.4g}")
    fitted = _scaled(scene, s, center, depth)
    return fitted, Fit(scale=s, center=tuple(float(v) for v in center), zero_parallax=depth, radius=radius * s,
                       near_limit=lo, far_limit=hi)
