"""Which measurements each sweep needs: the settings (sizes of every sweep), the jobs
(methods at one scene and rig) and the key a measurement is stored under."""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import HrtglError
from ..rig import DEFAULT_FILL, DEFAULT_RESOLVE, RESOLVES
from .variants import SceneSpec, city_variant, shipped, sphere_variant

SWEEPS = ("table3", "table4", "fig10", "scenes", "fig12", "fig13", "fig14-views", "fig14-size", "fig14-refs",
          "fig14-triangles")
NAMES = SWEEPS + ("all", "charts")
DENSE_STAGES = ("clear", "reproject", "free_space", "holefill", "edges", "trace")   # stage 2, as timed
TABLE4_STAGES = ("gbuffer", *DENSE_STAGES, "shade_interleave", "shade", "interleave")


@dataclass
class Settings:
    """Sizes of every sweep. ``full()`` is the seed's setting, ``quick()`` runs in seconds."""
    display: str = "seed-8k"
    views: int = 100                      # the base rig (seed Table 3)
    view_size: tuple[int, int] = (1024, 768)
    refs: int = 4
    fig14_refs: int = 3                   # seed Fig. 14 (a), (b) use 3 references
    frames: int = 3
    warmup: int = 1
    psnr_frames: int = 1                  # timed frames for the accuracy-only sweep (fig13)
    table_scenes: list[str] | None = None  # None: every scenes/*.toml
    fig14_scene: str = "knot"             # the seed's Figs. 12-14 use its ~1 K "monkey"
    views_list: list[int] = field(default_factory=lambda: [10, 25, 50, 100, 200])
    sizes: list[tuple[int, int]] = field(default_factory=lambda: [(256, 192), (512, 384), (768, 576), (1024, 768)])
    refs_list: list[int] = field(default_factory=lambda: [1, 2, 3, 4, 6, 8])
    scene_refs: list[int] = field(default_factory=lambda: [2, 4, 8])   # the per-scene sweep's HRT settings
    blocks: list[int] = field(default_factory=lambda: [1, 3, 8, 16, 42, 76])   # ~870 .. 5.0 M triangles
    shininess: list[float] = field(default_factory=lambda: [0.0, 8.0, 32.0, 128.0, 512.0])
    methods: list[str] | None = None      # None: hrt, dibr, ecvir (and brt where registered)
    fill: str = DEFAULT_FILL
    resolve: str = DEFAULT_RESOLVE
    panel_pass: str = "auto"
    scene_dir: Path = Path("scenes")

    @classmethod
    def full(cls, **changes) -> "Settings":
        return replace(cls(), **{k: v for k, v in changes.items() if v is not None})

    @classmethod
    def quick(cls, **changes) -> "Settings":
        base = cls(display="test-small", views=8, view_size=(64, 48), refs=2, fig14_refs=2, frames=1,
                   table_scenes=["knot", "deep"], views_list=[4, 8], sizes=[(32, 24), (64, 48)],
                   refs_list=[1, 2, 3], scene_refs=[2, 3], blocks=[1, 2], shininess=[0.0, 32.0])
        return replace(base, **{k: v for k, v in changes.items() if v is not None})


def settings_json(s: Settings) -> dict:
    d = {k: getattr(s, k) for k in s.__dataclass_fields__}
    d["scene_dir"] = str(s.scene_dir)
    d["view_size"] = list(s.view_size)
    d["sizes"] = [list(x) for x in s.sizes]
    return d


def default_methods() -> list[str]:
    from ..methods import REGISTRY
    return [m for m in ("hrt", "dibr", "ecvir", "brt") if m in REGISTRY]


def trait(method: str, name: str, unknown: bool) -> bool:
    """A method class's trait (hrtgl/methods/base.py), ``unknown`` for a name not registered."""
    from ..methods import REGISTRY
    cls = REGISTRY.get(method)
    return unknown if cls is None else bool(getattr(cls, name))


@dataclass(frozen=True)
class Job:
    """Methods to measure at one (scene, rig)."""
    scene: SceneSpec
    views: int
    view_size: tuple[int, int]
    refs: int
    methods: tuple[str, ...]
    frames: int
    resolve: str | None = None   # HRT's --resolve for this job (None: the run's)


def record_key(scene_id: str, display_id: str, method: str, views: int, view_size, refs: int, fill: str,
               resolve: str) -> str:
    m = str(refs) if trait(method, "uses_refs", True) else "-"
    return f"{scene_id}/{display_id}/{method}/n{views}/{view_size[0]}x{view_size[1]}/m{m}/{fill}/{resolve}"


def shipped_scenes(settings: Settings) -> list[str]:
    if settings.table_scenes is not None:
        return list(settings.table_scenes)
    found = sorted(p.stem for p in Path(settings.scene_dir).glob("*.toml"))
    if not found:
        raise HrtglError(f"{settings.scene_dir}: no scene files (*.toml) to benchmark")
    return found


def sweep_jobs(name: str, s: Settings) -> list[Job]:
    """The measurements one sweep needs (several sweeps share measurements)."""
    # BRT (one ray per panel subpixel) only in Table 3 unless --methods names it
    methods = tuple(s.methods or [m for m in default_methods() if m != "brt"])
    warping = tuple(m for m in methods if m != "ecvir")
    with_truth = tuple(dict.fromkeys(methods + ("ecvir",)))
    table3 = tuple(dict.fromkeys(tuple(s.methods or default_methods()) + ("ecvir",)))
    base = dict(views=s.views, view_size=tuple(s.view_size), refs=s.refs, frames=s.frames)
    if name == "table3":
        return [Job(shipped(sc), methods=table3, **base) for sc in shipped_scenes(s)]
    if name == "table4":
        return [Job(shipped(sc), methods=("hrt",), **base) for sc in shipped_scenes(s)]
    if name == "fig10":
        return [Job(shipped(sc), methods=warping, **base) for sc in shipped_scenes(s)]
    if name == "scenes":
        # per scene, speed against accuracy: HRT with several reference counts and both ways of
        # resolving what no reference saw, beside DIBR, BRT and ECVIR at the Table 3 rig
        jobs = []
        for sc in shipped_scenes(s):
            jobs.append(Job(shipped(sc), methods=table3, **dict(base, frames=s.psnr_frames)))
            for m in s.scene_refs:
                for resolve in RESOLVES:
                    if "hrt" in methods and (m, resolve) != (s.refs, s.resolve):
                        jobs.append(Job(shipped(sc), methods=("hrt",), resolve=resolve,
                                        **dict(base, refs=min(m, s.views), frames=s.psnr_frames)))
        return jobs
    if name == "fig12":
        return [Job(shipped(s.fig14_scene), methods=("hrt",), **dict(base, refs=m)) for m in s.refs_list]
    if name == "fig13":
        return [Job(sphere_variant(x), methods=warping, **dict(base, frames=s.psnr_frames)) for x in s.shininess]
    if name == "fig14-views":
        return [Job(shipped(s.fig14_scene), methods=with_truth, **dict(base, views=n, refs=min(s.fig14_refs, n)))
                for n in s.views_list]
    if name == "fig14-size":
        return [Job(shipped(s.fig14_scene), methods=with_truth, **dict(base, view_size=tuple(sz), refs=s.fig14_refs))
                for sz in s.sizes]
    if name == "fig14-refs":
        return [Job(shipped(s.fig14_scene), methods=with_truth, **dict(base, refs=m)) for m in s.refs_list]
    if name == "fig14-triangles":
        return [Job(city_variant(b), methods=with_truth, **base) for b in s.blocks]
    raise HrtglError(f"sweep '{name}': must be one of {', '.join(NAMES)}")


def expand(names) -> list[str]:
    out = []
    for name in names:
        if name not in NAMES:
            raise HrtglError(f"sweep '{name}': must be one of {', '.join(NAMES)}")
        for n in (SWEEPS if name == "all" else () if name == "charts" else (name,)):
            if n not in out:
                out.append(n)
    return out
