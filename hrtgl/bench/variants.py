"""The scenes and displays the sweeps run on: shipped files, and variants of them (the city
with B x B blocks, one sphere per shininess, a display lens that reaches every view) built
from the files' tables in memory and validated by the same loaders."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import HrtglError
from ..tomlread import load_toml


@dataclass(frozen=True)
class SceneSpec:
    """A scene to load: a shipped file, or a variant of one."""
    id: str
    base: str                 # stem of the shipped scene it comes from
    params: tuple = ()        # what the variant changes, e.g. (("blocks", 8),)


def shipped(stem: str) -> SceneSpec:
    """The shipped scene ``stem`` unchanged."""
    return SceneSpec(stem, stem)


def city_variant(blocks: int) -> SceneSpec:
    """The shipped city with ``blocks`` x ``blocks`` buildings over the same footprint."""
    return SceneSpec(f"city-b{blocks}", "city", (("blocks", int(blocks)),))


def sphere_variant(shininess: float) -> SceneSpec:
    """One large sphere of the spheres scene's material with the given shininess, over a
    diffuse floor (so the sphere's highlight is the only view-dependent light)."""
    return SceneSpec(f"sphere-s{shininess:g}", "spheres", (("shininess", float(shininess)),))


def scene_file(scene_dir: Path, stem: str) -> Path:
    path = Path(scene_dir) / f"{stem}.toml"
    if not path.is_file():
        raise HrtglError(f"{path}: scene file not found (bench --scene-dir names the folder of the shipped scenes)")
    return path


def variant_data(spec: SceneSpec, scene_dir: Path) -> dict:
    """The tables of the variant ``spec``: its base scene file's, changed."""
    path = scene_file(scene_dir, spec.base)
    data = load_toml(path, "scene")
    params = dict(spec.params)
    data["name"] = spec.id
    if spec.base == "city":
        for obj in data["objects"]:
            if obj.get("primitive") == "city":
                p = dict(obj.get("params", {}))
                extent = p.get("blocks", 36) * p.get("block_size", 1.0)
                p["blocks"] = params["blocks"]
                p["block_size"] = float(extent) / params["blocks"]
                obj["params"] = p
    elif spec.base == "spheres":
        spheres = [o for o in data["objects"] if o.get("primitive") == "icosphere"]
        if not spheres:
            raise HrtglError(f"{path}: [[objects]] has no icosphere to vary")
        sphere = dict(spheres[len(spheres) // 2])
        sphere["name"] = "sphere"
        sphere["params"] = dict(sphere.get("params", {}), radius=1.6)
        sphere["translate"] = [0.0, 0.9, 0.0]
        sphere["material"] = dict(sphere.get("material", {}), shininess=params["shininess"])
        others = []
        for o in data["objects"]:
            if o.get("primitive") != "icosphere":
                o = dict(o)
                o["material"] = {"diffuse": o.get("material", {}).get("diffuse", [0.8, 0.8, 0.8])}
                others.append(o)
        data["objects"] = [sphere] + others
    else:
        raise HrtglError(f"no variant of scene '{spec.base}'")
    return data


class Variants:
    """Loads scenes and displays, shipped or varied, keeping the last of each."""

    def __init__(self, scene_dir: Path):
        self.scene_dir = Path(scene_dir)
        self._scenes: dict[str, object] = {}
        self._displays: dict[tuple, tuple] = {}
        self._bases: dict[str, object] = {}

    def scene(self, spec: SceneSpec):
        from ..scene import load_scene, scene_from_dict
        if spec.id not in self._scenes:
            if not spec.params:
                scene = load_scene(scene_file(self.scene_dir, spec.base))
            else:
                # the base file's path: errors name it, and its mesh paths stay relative to it
                scene = scene_from_dict(variant_data(spec, self.scene_dir), scene_file(self.scene_dir, spec.base))
            self._scenes = {spec.id: scene}   # keep one loaded scene at a time
        return self._scenes[spec.id]

    def display_for(self, name: str, views: int):
        """The display profile ``name``, or where its lens leaves some of ``views`` views
        without subpixels, a variant with the slant divided by the smallest integer that
        reaches them all (the seed's 8K lens has phases in steps of 1/100: 150 or 200
        views need 1/200). Returns (display, display id)."""
        key = (name, views)
        if key not in self._displays:
            self._displays[key] = self._display_for(name, views)
        return self._displays[key]

    def _display_for(self, name: str, views: int):
        from ..display import builtin_profiles, display_from_dict, load_display
        if name not in self._bases:
            self._bases[name] = load_display(name)
        base = self._bases[name]
        try:
            base.check_views(views)
            return base, base.name
        except HrtglError:
            pass
        path = builtin_profiles().get(name, Path(name))
        if path.suffix != ".toml":
            raise HrtglError(f"display '{name}' cannot show {views} views and is not a TOML profile to vary")
        data = load_toml(path, "display profile")
        slant = float(data["lens"]["slant_subpixels_per_row"])
        for k in range(2, 17):
            data["lens"]["slant_subpixels_per_row"] = slant / k
            data["name"] = f"{base.name}-slant{slant / k:g}"
            disp = display_from_dict(data, path)
            try:
                disp.check_views(views)
                return disp, disp.name
            except HrtglError:
                continue
        raise HrtglError(f"display '{name}': no slant variant reaches all {views} views")

    def close(self):
        self._scenes = {}
