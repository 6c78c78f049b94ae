"""Measuring: each (scene, display) loaded once, one Renderer per group, every rig's
methods timed frame by frame in rounds, PSNR against ECVIR, the write-only floor pass."""
from __future__ import annotations

import datetime
import os
import platform
import statistics
import sys
from pathlib import Path

import numpy as np

from ..provenance import cpu_count, source_state
from .plan import DENSE_STAGES, Job, Settings, expand, record_key, settings_json, sweep_jobs, trait
from .results import Results
from .variants import SceneSpec, Variants


def _loadavg():
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:
        return None


def _median_stages(runs: list[dict]) -> dict:
    names = list(dict.fromkeys(k for t in runs for k in t))
    return {k: statistics.median(t.get(k, 0.0) for t in runs) for k in names}


class Bench:
    """Runs sweeps on one context (``ctx``: an existing moderngl context, else a headless one)."""

    def __init__(self, out: Path, settings: Settings, *, ctx=None, force: bool = False, progress: bool = True,
                 command=None):
        from ..context import create_context, renderer_string
        self.settings = settings
        self.results = Results(out, force)
        self._own_ctx = ctx is None
        self.ctx = ctx if ctx is not None else create_context()
        self.renderer = renderer_string(self.ctx)
        self.state = source_state()
        self.progress = progress
        self.run_id = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
        self._run_entry = {
            "id": self.run_id, "command": list(command if command is not None else sys.argv),
            "renderer": self.renderer, "cpu_count": cpu_count(), **self.state,
            "platform": platform.platform(), "python": platform.python_version(),
            "settings": settings_json(settings)}
        self.variants = Variants(settings.scene_dir)

    def close(self):
        self.variants.close()
        if self._own_ctx and self.ctx is not None:
            self.ctx.release()
        self.ctx = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- planning
    def _keys(self, job: Job, display_id: str) -> list[tuple[str, str]]:
        s = self.settings
        return [(m, record_key(job.scene.id, display_id, m, job.views, job.view_size, job.refs, s.fill,
                               job.resolve or s.resolve))
                for m in job.methods]

    def run(self, names) -> dict:
        """Run the named sweeps (resuming); returns the results data."""
        sweeps = expand(names)
        if not sweeps:
            return self.results.data
        self.results.data["runs"].append(dict(self._run_entry, sweeps=sweeps))
        todo = []      # (job, display id, [(method, key)])
        for name in sweeps:
            keys = []
            for job in sweep_jobs(name, self.settings):
                _, disp_id = self.variants.display_for(self.settings.display, job.views)
                pairs = self._keys(job, disp_id)
                keys += [k for _, k in pairs]
                todo.append((job, disp_id, pairs))
            # a sweep's tables and charts show what every run of it in this folder measured
            # (e.g. `table3 --methods brt` adds a column); --force starts over
            prev = self.results.data["sweeps"].get(name, {})
            self.results.data["sweeps"][name] = {
                "keys": list(dict.fromkeys(prev.get("keys", []) + keys)),
                "runs": prev.get("runs", []) + [{"run": self.run_id, "settings": settings_json(self.settings)}]}
        self.results.save()
        # every measurement once, grouped by (scene, display) so each scene loads once
        groups: dict[tuple, dict] = {}
        for job, disp_id, pairs in todo:
            g = groups.setdefault((job.scene, disp_id), {})
            for method, key in pairs:
                if key in g or self.results.reusable(key, self.renderer, job.frames):
                    continue
                g[key] = (job, method)
        total = sum(len(g) for g in groups.values())
        from tqdm import tqdm
        bar = tqdm(total=total, desc="bench", unit="run", file=sys.stderr, disable=not self.progress)
        try:
            for (scene_spec, disp_id), items in groups.items():
                if items:
                    self._measure_group(scene_spec, disp_id, items, bar)
        finally:
            bar.close()
        return self.results.data

    # -- one scene and display
    def _measure_group(self, scene_spec: SceneSpec, disp_id: str, items: dict, bar) -> None:
        from ..gl import release_framebuffer
        from ..renderer import Renderer
        s = self.settings
        scene = self.variants.scene(scene_spec)
        first = next(iter(items.values()))[0]
        display, _ = self.variants.display_for(s.display, first.views)
        by_rig: dict[tuple, list] = {}
        for key, (job, method) in items.items():
            by_rig.setdefault((job.views, job.view_size, job.refs, job.resolve or s.resolve), []).append(
                (key, job, method))
        with Renderer(scene, display, ctx=self.ctx, fill=s.fill, resolve=s.resolve, panel_pass=s.panel_pass,
                      views=first.views, refs=first.refs,
                      view_size=first.view_size) as r:
            rb = self.ctx.renderbuffer(display.size, components=4)
            fbo = self.ctx.framebuffer(color_attachments=[rb])
            truth, truth_key = None, None
            try:
                for (views, size, refs, resolve), entries in by_rig.items():
                    r.set_rig(views=views, view_size=tuple(size), refs=min(refs, views))
                    r.set_resolve(resolve)
                    if truth_key != (views, size):
                        truth, truth_key = None, None
                    # ECVIR last in every round: after the last one its frame is the PSNR truth
                    entries.sort(key=lambda e: e[2] == "ecvir")
                    records = self._time_rig(r, fbo, scene_spec, disp_id, entries, bar)
                    if truth is None:
                        truth, truth_key = r.views(0, method="ecvir"), (views, size)
                    for (key, job, method), rec in zip(entries, records):
                        if method != "ecvir":
                            bar.set_description(f"{key} PSNR")
                            self._quality(r, method, truth, rec)
                        self.results.put(rec)
                        bar.update(1)
            finally:
                release_framebuffer(self.ctx, fbo, rb)

    def _time_rig(self, r, fbo, scene_spec, disp_id, entries, bar) -> list[dict]:
        """Time every method of one rig, frame by frame in rounds (method A, B, ..., floor;
        then again), so that all of them see the same load on a shared machine."""
        from ..stages.common import StageTimer
        from ..stages.floor import FloorPass
        s = self.settings
        frames = max(job.frames for _, job, _ in entries)
        rig = r.rig
        floor = (FloorPass(self.ctx, r.programs, rig.view_size, rig.views)
                 if any(trait(m, "warps", False) for _, _, m in entries) else None)
        timer = StageTimer(self.ctx)
        runs = {key: [] for key, _, _ in entries}
        first, floor_ms = {}, []
        load0 = _loadavg()
        try:
            for i in range(s.warmup + frames):
                for key, job, method in entries:
                    bar.set_description(f"{key} frame {i + 1}/{s.warmup + frames}")
                    r.render_to(fbo, 0, method)
                    t = r.timings
                    if i == 0:
                        first[key] = t["total"]
                    if i >= s.warmup:
                        runs[key].append(t)
                if floor is not None:
                    timer.reset()
                    floor.run(timer)
                    if i >= s.warmup:
                        floor_ms.append(timer.times["floor"])
        finally:
            if floor is not None:
                floor.release()
        load1 = _loadavg()
        out = []
        for key, job, method in entries:
            stages = _median_stages(runs[key])
            rec = {
                "key": key, "scene": scene_spec.id, "scene_base": scene_spec.base,
                "scene_params": dict(scene_spec.params), "triangles": int(r.geometry.triangles), "method": method,
                "display": disp_id, "panel": list(r.display.size), "views": rig.views,
                "view_size": list(rig.view_size), "refs": rig.refs if trait(method, "uses_refs", True) else None,
                "ref_views": list(rig.ref_views) if trait(method, "uses_refs", True) else None,
                "viewing_angle": rig.viewing_angle, "fill": s.fill,
                # what each method does with the pixels no reference saw: DIBR always fills,
                # ECVIR and BRT have no such pixels
                "resolve": r.resolve if method == "hrt" else ("fill" if method == "dibr" else None),
                "free_space": r.free_space if method == "hrt" else (False if method == "dibr" else None),
                "panel_pass": s.panel_pass, "panel_path": r.panel_pass_for(method),
                "frames": frames, "warmup": s.warmup, "first_frame_ms": first[key],
                "frame_ms": statistics.median(t["total"] for t in runs[key]),
                "frame_ms_all": [t["total"] for t in runs[key]],
                "stages_ms": {k: v for k, v in stages.items() if k != "total"},
                "timed_with": [m for _, _, m in entries], "loadavg": [load0, load1],
                "renderer": self.renderer, "cpu_count": cpu_count(), **self.state, "run": self.run_id,
                "measured": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            }
            if trait(method, "warps", False) and floor_ms:
                rec["floor_ms"] = statistics.median(floor_ms)
                rec["dense_ms"] = sum(rec["stages_ms"].get(k, 0.0) for k in DENSE_STAGES)
                rec["dense_floor_ratio"] = rec["dense_ms"] / rec["floor_ms"] if rec["floor_ms"] > 0 else None
            out.append(rec)
        return out

    def _quality(self, r, method, truth, rec) -> None:
        from ..metrics import psnr_per_view
        views = r.views(0, method=method)
        p = psnr_per_view(views, truth)
        # the quality number is over the new (non-reference) views: a colour method reproduces its
        # references exactly, which the capped 100 dB of an identical view would count as a gain
        new = np.ones(len(p), bool)
        new[list(r.rig.ref_views)] = False
        if not new.any():
            new[:] = True
        q = p[new]
        rec.update(psnr_mean=float(q.mean()), psnr_worst=float(q.min()),
                   psnr_worst_view=int(np.flatnonzero(new)[q.argmin()]), psnr_mean_all=float(p.mean()),
                   psnr_views=[round(float(v), 3) for v in p])
