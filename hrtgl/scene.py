"""Scene files (TOML) loaded into frozen dataclasses.

A scene carries only what Blinn-Phong deferred shading needs: a centre
camera, an optional rig section, point lights, objects (a primitive or a mesh
file, a transform, a Blinn-Phong material), a background colour, and an
optional turntable animation. See docs/scenes.md for every key.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import HrtglError
from .rig import MAX_ANGLE, MAX_COORDINATE, MAX_REFS, MAX_TEXTURE_SIDE, MAX_VIEWS, MIN_VIEW_SIDE
from .tomlread import Table, load_toml

# primitive name -> {parameter: (default, lo, hi, is_int)}
PRIMITIVES: dict[str, dict[str, tuple]] = {
    "box": {"extents": ((1.0, 1.0, 1.0), 1e-6, 1e6, False)},
    "icosphere": {"radius": (1.0, 1e-6, 1e6, False), "subdivisions": (3, 0, 7, True)},
    "uv_sphere": {"radius": (1.0, 1e-6, 1e6, False), "rings": (32, 3, 2048, True), "segments": (64, 3, 4096, True)},
    "cylinder": {"radius": (0.5, 1e-6, 1e6, False), "height": (1.0, 1e-6, 1e6, False), "sections": (32, 3, 4096, True)},
    "capsule": {"radius": (0.5, 1e-6, 1e6, False), "height": (1.0, 0.0, 1e6, False), "count": (32, 4, 1024, True)},
    "cone": {"radius": (0.5, 1e-6, 1e6, False), "height": (1.0, 1e-6, 1e6, False), "sections": (32, 3, 4096, True)},
    "torus": {"major_radius": (1.0, 1e-6, 1e6, False), "minor_radius": (0.25, 1e-6, 1e6, False),
              "major_sections": (64, 3, 4096, True), "minor_sections": (32, 3, 4096, True)},
    "plane": {"size": ((1.0, 1.0), 1e-6, 1e6, False)},
    # procedural generators in hrtgl/procedural.py
    "torus_knot": {"p": (2, 1, 16, True), "q": (3, 1, 16, True), "radius": (1.0, 1e-6, 1e6, False),
                   "tube": (0.3, 1e-6, 1e6, False), "segments": (128, 8, 100000, True),
                   "sides": (16, 3, 1024, True)},
    "bumpy_sphere": {"radius": (1.0, 1e-6, 1e6, False), "subdivisions": (6, 0, 8, True),
                     "bumps": (0.08, 0.0, 0.9, False), "frequency": (5, 1, 64, True)},
    "city": {"blocks": (36, 1, 400, True), "block_size": (1.0, 1e-6, 1e6, False),
             "floors": (18, 1, 400, True), "columns": (6, 1, 400, True), "seed": (1, 0, 2**31 - 1, True)},
}

MAX_LIGHTS = 8
MAX_PRIMITIVE_TRIANGLES = 50_000_000   # like meshes.MAX_MESH_TRIANGLES: a few GB to build, not hundreds


def primitive_triangles(kind: str, p: dict) -> int:
    """Triangles a primitive with these params makes (an upper bound where trimesh rounds)."""
    return {
        "box": lambda: 12, "plane": lambda: 2,
        "icosphere": lambda: 20 * 4 ** p["subdivisions"],
        "bumpy_sphere": lambda: 20 * 4 ** p["subdivisions"],
        "uv_sphere": lambda: 4 * (p["rings"] + 1) * (p["segments"] + 1),
        "cylinder": lambda: 4 * p["sections"], "cone": lambda: 2 * p["sections"],
        "capsule": lambda: 2 * (p["count"] + 1) ** 2,
        "torus": lambda: 2 * p["major_sections"] * p["minor_sections"],
        "torus_knot": lambda: 2 * p["segments"] * p["sides"],
        "city": lambda: p["blocks"] ** 2 * (8 * p["floors"] * p["columns"] + 2),
    }[kind]()
# Ranges that keep every product the shaders form finite in float32 (|world| <= MAX_COORDINATE,
# hrtgl/rig.py) and shininess representable in the G-buffer's float16.
MIN_FOV = 0.01           # degrees
MIN_NEAR, MAX_FAR = 1e-6, 1e15
MIN_SHININESS, MAX_SHININESS = 1e-3, 1e4
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".gltf", ".glb", ".off")


@dataclass(frozen=True)
class Camera:
    """Centre camera. Angles in degrees; distances in scene units."""
    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 40.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class RigSpec:
    """Rig values a scene may set; None means 'take the display's or the default'."""
    views: int | None = None
    refs: int | None = None
    zero_parallax: float | None = None
    viewing_angle: float | None = None
    spacing: float | None = None
    view_size: tuple[int, int] | None = None


@dataclass(frozen=True)
class Light:
    """Point light: position (scene units), colour (linear RGB), ambient factor."""
    position: tuple[float, float, float]
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    ambient: float = 0.1


@dataclass(frozen=True)
class Material:
    """Blinn-Phong: diffuse and specular RGB in [0, 1]; shininess 0 means no specular term."""
    diffuse: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shininess: float = 0.0


@dataclass(frozen=True)
class SceneObject:
    """A primitive (``primitive`` + ``params``) or a mesh file (``mesh``, absolute path)."""
    name: str
    primitive: str | None
    params: tuple[tuple[str, object], ...]
    mesh: Path | None
    material: Material
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    animated: bool = True
    material_given: bool = False   # the TOML has [objects.material] (it overrides a mesh file's own)

    def model_matrix(self) -> np.ndarray:
        """4x4 float64, column-vector convention: translate * rotate(Z*Y*X) * scale."""
        return translation(self.translate) @ euler_xyz(self.rotate) @ np.diag([*self.scale, 1.0])


@dataclass(frozen=True)
class Turntable:
    """Rotation of every animated object about ``axis`` through ``center``, per frame."""
    degrees_per_frame: float = 1.0
    axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def matrix(self, frame: int) -> np.ndarray:
        angle = np.radians(self.degrees_per_frame * frame)
        return translation(self.center) @ axis_angle(self.axis, angle) @ translation(-np.asarray(self.center))


@dataclass(frozen=True)
class Scene:
    path: Path
    name: str
    camera: Camera
    rig: RigSpec
    lights: tuple[Light, ...]
    objects: tuple[SceneObject, ...]
    background: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turntable: Turntable | None = None
    frames: int = 1

    def object_matrix(self, obj: SceneObject, frame: int) -> np.ndarray:
        m = obj.model_matrix()
        if self.turntable is not None and obj.animated:
            m = self.turntable.matrix(frame) @ m
        return m


def translation(t) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = t
    return m


def axis_angle(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    r = np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                  [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                  [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])
    m = np.eye(4)
    m[:3, :3] = r
    return m


def euler_xyz(degrees) -> np.ndarray:
    rx, ry, rz = np.radians(degrees)
    return axis_angle((0, 0, 1), rz) @ axis_angle((0, 1, 0), ry) @ axis_angle((1, 0, 0), rx)


def _camera(t: Table) -> Camera:
    cam = Camera(
        position=t.vector("position", required=True, lo=-MAX_COORDINATE, hi=MAX_COORDINATE),
        target=t.vector("target", required=True, lo=-MAX_COORDINATE, hi=MAX_COORDINATE),
        up=t.vector("up", default=(0.0, 1.0, 0.0)),
        fov_y=t.number("fov_y", 40.0, lo=0.0, hi=180.0, lo_open=True, hi_open=True),
        near=t.number("near", 0.1, lo=0.0, lo_open=True),
        far=t.number("far", 100.0, lo=0.0, lo_open=True),
    )
    t.finish()
    if cam.fov_y < MIN_FOV:
        t.fail("fov_y", f"must be at least {MIN_FOV:g} degrees")
    if cam.near < MIN_NEAR:
        t.fail("near", f"must be at least {MIN_NEAR:g}")
    if cam.far > MAX_FAR:
        t.fail("far", f"must be at most {MAX_FAR:g}")
    forward = np.subtract(cam.target, cam.position)
    if np.linalg.norm(forward) < 1e-12:
        t.fail("target", "must differ from position")
    if np.linalg.norm(np.cross(forward, cam.up)) < 1e-9 * np.linalg.norm(forward) * max(np.linalg.norm(cam.up), 1e-300):
        t.fail("up", "must not be parallel to the viewing direction (target - position)")
    if cam.far <= cam.near:
        t.fail("far", f"must be greater than near ({cam.near:g})")
    if cam.far / cam.near > 1e9:
        t.fail("far", "far / near must be at most 1e9")
    return cam


def _rig(t: Table | None, cam: Camera) -> RigSpec:
    if t is None:
        return RigSpec()
    size = t.raw("view_size")
    if size is not None:
        if (not isinstance(size, list) or len(size) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) for v in size)
                or not all(MIN_VIEW_SIDE <= v <= MAX_TEXTURE_SIDE for v in size)):
            t.fail("view_size", f"must be [width, height], integers in {MIN_VIEW_SIDE}..{MAX_TEXTURE_SIDE}")
        size = (int(size[0]), int(size[1]))
    rig = RigSpec(
        views=t.integer("views", lo=1, hi=MAX_VIEWS),
        refs=t.integer("refs", lo=1, hi=MAX_REFS),
        zero_parallax=t.number("zero_parallax", lo=0.0, lo_open=True, hi=MAX_COORDINATE),
        viewing_angle=t.number("viewing_angle", lo=0.0, hi=MAX_ANGLE, hi_open=True),
        spacing=t.number("spacing", lo=0.0, hi=MAX_COORDINATE),
        view_size=size,
    )
    t.finish()
    if rig.viewing_angle is not None and rig.spacing is not None:
        t.fail("spacing", "give either viewing_angle or spacing, not both")
    if rig.zero_parallax is not None and rig.zero_parallax <= cam.near:
        t.fail("zero_parallax", f"must be greater than the camera's near plane ({cam.near:g})")
    if rig.views is not None and rig.refs is not None and rig.refs > rig.views:
        t.fail("refs", f"must be at most views ({rig.views})")
    return rig


def _light(t: Table) -> Light:
    light = Light(position=t.vector("position", required=True, lo=-MAX_COORDINATE, hi=MAX_COORDINATE),
                  color=t.vector("color", default=(1.0, 1.0, 1.0), lo=0.0, hi=1e3),
                  ambient=t.number("ambient", 0.1, lo=0.0, hi=1.0))
    t.finish()
    return light


def _material(t: Table | None) -> Material:
    if t is None:
        return Material()
    m = Material(diffuse=t.vector("diffuse", default=(0.8, 0.8, 0.8), lo=0.0, hi=1.0),
                 specular=t.vector("specular", default=(0.0, 0.0, 0.0), lo=0.0, hi=1.0),
                 shininess=t.number("shininess", 0.0, lo=0.0, hi=MAX_SHININESS))
    t.finish()
    if 0.0 < m.shininess < MIN_SHININESS:
        # the G-buffer's float16 would flush it to 0 (no specular term), while pow(x, tiny) ~ 1
        t.fail("shininess", f"must be 0 (no specular term) or in [{MIN_SHININESS:g}, {MAX_SHININESS:g}]")
    return m


def _params(t: Table | None, kind: str, owner: Table) -> tuple:
    spec = PRIMITIVES[kind]
    out = []
    if t is None:
        t = Table({}, owner.file, owner.section + ".params")
    for key, (default, lo, hi, is_int) in spec.items():
        if isinstance(default, tuple):
            value = t.vector(key, length=len(default), default=default, lo=lo, hi=hi)
        elif is_int:
            value = t.integer(key, default, lo=lo, hi=hi)
        else:
            value = t.number(key, default, lo=lo, hi=hi)
        out.append((key, value))
    t.finish()
    tris = primitive_triangles(kind, dict(out))
    if tris > MAX_PRIMITIVE_TRIANGLES:
        raise HrtglError(f"{t.file}: [{t.section}]: {kind} with these params makes about {tris:,} triangles; "
                         f"at most {MAX_PRIMITIVE_TRIANGLES:,} are supported")
    return tuple(out)


def _object(t: Table, index: int, base: Path) -> SceneObject:
    primitive = t.string("primitive", choices=set(PRIMITIVES))
    mesh = t.string("mesh")
    if (primitive is None) == (mesh is None):
        raise HrtglError(f"{t.file}: [{t.section}]: give exactly one of 'primitive' or 'mesh'")
    params = _params(t.table("params"), primitive, t) if primitive else ()
    if mesh is not None:
        if primitive is None and t.has("params"):
            t.fail("params", "only primitives take params")
        path = (base / mesh).resolve()
        if path.suffix.lower() not in MESH_SUFFIXES:
            t.fail("mesh", "must be a mesh file ending in " + ", ".join(MESH_SUFFIXES))
        mesh = path
    scale = t.raw("scale", 1.0)
    if isinstance(scale, (int, float)) and not isinstance(scale, bool):
        scale = t.number("scale", 1.0, lo=0.0, lo_open=True, hi=1e9)
        scale = (scale, scale, scale)
    else:
        scale = t.vector("scale", default=(1.0, 1.0, 1.0), lo=1e-9, hi=1e9)
    obj = SceneObject(
        name=t.string("name", default=f"object{index}"),
        primitive=primitive, params=params, mesh=mesh,
        material=_material(t.table("material")),
        translate=t.vector("translate", default=(0.0, 0.0, 0.0), lo=-MAX_COORDINATE, hi=MAX_COORDINATE),
        rotate=t.vector("rotate", default=(0.0, 0.0, 0.0)),
        scale=scale,
        animated=t.boolean("animated", True),
        material_given=t.has("material"),
    )
    t.finish()
    return obj


def load_scene(path) -> Scene:
    """Load and validate a scene TOML file. Raises HrtglError naming file and key."""
    path = Path(path)
    return scene_from_dict(load_toml(path, "scene"), path)


def scene_from_dict(data: dict, path) -> Scene:
    """Validate a scene's tables (as a TOML file parses to) into a Scene, as load_scene does;
    ``path`` names the scene in errors, gives the default name, and is the folder mesh
    paths are relative to."""
    path = Path(path)
    top = Table(data, path)
    name = top.string("name", default=path.stem)
    cam = _camera(top.table("camera", required=True))
    rig = _rig(top.table("rig"), cam)
    lights = tuple(_light(t) for t in top.tables("lights"))
    if not lights:
        top.fail("lights", "at least one [[lights]] table is required")
    if len(lights) > MAX_LIGHTS:
        raise HrtglError(f"{path}: [[lights]]: {len(lights)} lights, at most {MAX_LIGHTS} are supported")
    objects = tuple(_object(t, i, path.parent) for i, t in enumerate(top.tables("objects")))
    if not objects:
        top.fail("objects", "at least one [[objects]] table is required")
    background = top.vector("background", default=(0.0, 0.0, 0.0), lo=0.0, hi=1.0)
    anim = top.table("animation")
    turntable, frames = None, 1
    if anim is not None:
        frames = anim.integer("frames", 1, lo=1, hi=10**6)
        deg = anim.number("turntable_degrees_per_frame", 0.0, lo=-360.0, hi=360.0)
        axis = anim.vector("axis", default=(0.0, 1.0, 0.0))
        center = anim.vector("center", default=(0.0, 0.0, 0.0), lo=-MAX_COORDINATE, hi=MAX_COORDINATE)
        anim.finish()
        if np.linalg.norm(axis) < 1e-12:
            anim.fail("axis", "must not be the zero vector")
        if deg != 0.0:
            turntable = Turntable(deg, axis, center)
    top.finish()
    return Scene(path=path, name=name, camera=cam, rig=rig, lights=lights, objects=objects,
                 background=background, turntable=turntable, frames=frames)
