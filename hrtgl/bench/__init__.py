"""Benchmarks: named sweeps of frame time and PSNR, a thin client of the Renderer.

A sweep plans measurements (scene x display x rig x method); each measurement is
one Renderer frame rendered ``warmup + frames`` times into a panel-sized
framebuffer (``r.render_to``, no readback), timed per stage by the Renderer's
StageTimer (ctx.finish() + perf_counter around every stage), of which the
median of the ``frames`` after the warm-up is kept (the first frame pays for
shader compilation and llvmpipe's JIT). The methods of one rig are timed in
rounds (one frame of each, then the next), so that on a shared machine they
see the same load. Every warping method also gets the mean
PSNR of its views against ECVIR's from the same rig, and every HRT/DIBR
measurement a write-only floor pass over the same N x W x H pixels
(stages/floor.py), so the dense stage can be given as a multiple of pure
memory traffic.

Results go to ``<out>/results.json`` after every measurement (atomically), keyed
so that a rerun resumes: a measurement already there (same GL renderer, at least
as many frames) is not repeated; ``--force`` starts a new file. Charts (PNG, matplotlib Agg) and ``tables.md`` are
drawn from that file. ``--quick`` shrinks every sweep to seconds (tests).

Sweeps (the seed paper's tables and figures): table3, table4, fig10, scenes, fig12,
fig13, fig14-views, fig14-size, fig14-refs, fig14-triangles; ``all`` runs every
one; ``charts`` only redraws from the JSON.

Modules by job: plan (the settings and the measurements each sweep needs), variants
(the scenes and displays they run on, varied in memory), measure (the Bench: Renderer
frames timed per stage, PSNR), results (results.json and its summaries), charts (PNG)
and report (tables.md, the README block).
"""
from __future__ import annotations

# what the command (hrtgl/commands/bench.py) and the tests use
from .charts import CHARTS, pyplot, scene_front
from .measure import Bench
from .plan import DENSE_STAGES, NAMES, SWEEPS, Settings, expand, sweep_jobs
from .report import README_BEGIN, README_END, TABLES, tables_markdown, update_readme, write_outputs
from .results import FORMAT, RESULTS, crossover, pareto
from .variants import Variants, city_variant, sphere_variant, variant_data

__all__ = ["CHARTS", "DENSE_STAGES", "FORMAT", "NAMES", "README_BEGIN", "README_END", "RESULTS", "SWEEPS", "TABLES",
           "Bench", "Settings", "Variants", "city_variant", "crossover", "expand", "pareto", "pyplot", "scene_front",
           "sphere_variant", "sweep_jobs", "tables_markdown", "update_readme", "variant_data", "write_outputs"]
