"""The bench's charts: one PNG per sweep (matplotlib Agg, the ``bench`` extra) drawn from
results.json; matplotlib is imported only when a chart is drawn."""
from __future__ import annotations

import io
import math
from pathlib import Path

from ..errors import HrtglError
from ..output import atomic_write_bytes
from .plan import TABLE4_STAGES
from .results import by_scene, machine_line, pareto, summarize, sweep_records

CHARTS = [("speed-accuracy", "per scene: frame time vs PSNR of the new views, Pareto front"),
          ("table3", "Table 3: frame time per scene"),
          ("table4", "Table 4: HRT stages per scene"), ("fig10", "Fig. 10: PSNR per scene"),
          ("fig12", "Fig. 12: PSNR vs reference count"), ("fig13", "Fig. 13: PSNR vs shininess"),
          ("fig14-views", "Fig. 14: frame time vs views"), ("fig14-size", "Fig. 14: frame time vs view size"),
          ("fig14-refs", "Fig. 14: frame time vs reference count"),
          ("fig14-triangles", "Fig. 14: frame time vs triangles")]
COLORS = {"hrt": "tab:blue", "dibr": "tab:orange", "ecvir": "tab:green", "brt": "tab:red"}
PSNR_LABEL = "PSNR against ECVIR (dB, new views)"


def pyplot():
    """matplotlib.pyplot on the Agg backend; HrtglError naming the extra where matplotlib is
    not installed (rendering and playing do not need it)."""
    try:
        import matplotlib
    except ImportError:
        raise HrtglError("hrtgl bench draws its charts with matplotlib, which is not installed: "
                         "pip install 'hrtgl[bench]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def setting_label(rec: dict) -> str:
    """A measurement's method and setting, as the per-scene chart labels it."""
    if rec["method"] == "hrt":
        return f"HRT m{rec['refs']} {rec.get('resolve') or ''}".strip()
    if rec.get("refs"):
        return f"{rec['method'].upper()} m{rec['refs']}"
    return rec["method"].upper()


def scene_front(recs: list[dict]) -> list[dict]:
    """The measurements of one scene that nothing beats, by time: faster than ECVIR (exact,
    so it beats everything slower) and not beaten in both time and PSNR by another; then
    ECVIR itself."""
    ecvir = next((r for r in recs if r["method"] == "ecvir"), None)
    pts = [r for r in recs if r.get("psnr_mean") is not None
           and (ecvir is None or r["frame_ms"] < ecvir["frame_ms"])]
    front = [pts[i] for i in pareto([(r["frame_ms"], r["psnr_mean"]) for r in pts])]
    return front + ([ecvir] if ecvir is not None else [])


def speed_accuracy_panel(ax, recs: list[dict], title: str) -> None:
    """One scene's panel of the speed-accuracy chart."""
    pts = [r for r in recs if r.get("psnr_mean") is not None]
    ecvir = next((r for r in recs if r["method"] == "ecvir"), None)
    top = max([r["psnr_mean"] for r in pts] + [30.0]) + 4.0     # where ECVIR (exact) is drawn
    for r in pts:
        ax.scatter([r["frame_ms"]], [r["psnr_mean"]], s=20, color=COLORS.get(r["method"]), zorder=3)
        ax.annotate(setting_label(r), (r["frame_ms"], r["psnr_mean"]), fontsize=6, xytext=(3, 2),
                    textcoords="offset points")
    if ecvir is not None:
        ax.axvline(ecvir["frame_ms"], color=COLORS["ecvir"], lw=0.8, alpha=0.6)
        ax.scatter([ecvir["frame_ms"]], [top], marker="*", s=60, color=COLORS["ecvir"], zorder=3)
        ax.annotate("ECVIR (exact)", (ecvir["frame_ms"], top), fontsize=6, xytext=(3, -8), textcoords="offset points")
    front = scene_front(recs)
    if front:
        xs = [r["frame_ms"] for r in front]
        ys = [top if r["method"] == "ecvir" else r["psnr_mean"] for r in front]
        ax.step(xs, ys, where="post", color="k", lw=0.8)
    ax.set_xscale("log")
    # a panel spans less than a decade: label only the decades and a few plain seconds
    # (matplotlib's minor labels, 2x10^3 3x10^3 ..., ran into each other)
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1000:g} s"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("frame time (log)", fontsize=7)
    ax.set_ylabel("PSNR, new views (dB)", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.grid(True, which="both", alpha=0.3)


# ---------------------------------------------------------------------------- one function per chart:
# (plt, data, summary) -> the figure, or None where its data do not exist

def speed_accuracy_chart(plt, data, summary):
    """Speed vs accuracy, one panel per scene: the "scenes" sweep (else Table 3 and Fig. 10)."""
    per_scene = sweep_records(data, "scenes") or (sweep_records(data, "table3") + sweep_records(data, "fig10"))
    scenes = by_scene(per_scene)
    if not scenes:
        return None
    cols = min(3, len(scenes))
    rows_n = math.ceil(len(scenes) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.6 * cols, 3.6 * rows_n + 0.6), squeeze=False)
    for ax, (scene, recs) in zip(axes.flat, scenes.items()):
        speed_accuracy_panel(ax, recs, scene)
    for ax in list(axes.flat)[len(scenes):]:
        ax.set_visible(False)
    fig.suptitle("Speed vs accuracy per scene: frame time against PSNR of the new views; black: the "
                 "Pareto front, ending at ECVIR (exact)", fontsize=9)
    fig.tight_layout(rect=(0, 0.02, 1, 0.96))
    return fig


def bar_chart(plt, rows, methods, value, labels, ylabel, title):
    """Bars per scene row, one per method, side by side."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    w = 0.8 / max(1, len(methods))
    for i, m in enumerate(methods):
        ax.bar([j + i * w for j in range(len(rows))], [value(r, m) or 0 for r in rows], w,
               color=COLORS.get(m), label=m.upper())
    ax.set_xticks([j + w * (len(methods) - 1) / 2 for j in range(len(rows))])
    ax.set_xticklabels(labels)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig, ax


def table3_chart(plt, data, summary):
    if "table3" not in summary:
        return None
    rows = summary["table3"]
    methods = [m for m in ("hrt", "dibr", "ecvir", "brt") if any(f"{m}_ms" in r for r in rows)]
    fig, ax = bar_chart(plt, rows, methods, lambda r, m: r.get(f"{m}_ms"),
                        [f"{r['scene']}\n{r.get('triangles', 0):,} tris" for r in rows], "one frame (ms, log)",
                        "Table 3: frame time per scene")
    ax.tick_params(axis="x", labelsize=8)
    ax.set_yscale("log")
    return fig


def table4_chart(plt, data, summary):
    if "table4" not in summary:
        return None
    rows = summary["table4"]
    stages = [k for k in TABLE4_STAGES if any(k in r for r in rows)]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    bottom = [0.0] * len(rows)
    for k in stages:
        vals = [r.get(k, 0.0) for r in rows]
        ax.bar(range(len(rows)), vals, 0.6, bottom=bottom, label=k)
        bottom = [b + v for b, v in zip(bottom, vals)]
    floor = [r.get("floor_ms") for r in rows]
    if all(f is not None for f in floor):
        ax.bar([i + 0.4 for i in range(len(rows))], floor, 0.15, color="k",
               label="write-only floor (N x W x H)")
    ax.set_xticks(range(len(rows)))
    ax.set_xticklabels([r["scene"] for r in rows])
    ax.set_ylabel("ms")
    ax.set_title("Table 4: HRT per-stage time")
    ax.legend(fontsize=8)
    return fig


def fig10_chart(plt, data, summary):
    if "fig10" not in summary:
        return None
    rows = summary["fig10"]
    methods = [m for m in ("hrt", "dibr", "brt") if any(m in r for r in rows)]
    fig, _ = bar_chart(plt, rows, methods, lambda r, m: r.get(m), [r["scene"] for r in rows], PSNR_LABEL,
                       "Fig. 10: PSNR per scene")
    return fig


def line_chart(plt, recs, x, xlabel, title, y="frame_ms", ylabel="one frame (ms)", logy=True):
    """One line per method of ``y`` against ``x(record)``."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for method in dict.fromkeys(r["method"] for r in recs):
        sel = [r for r in recs if r["method"] == method and r.get(y) is not None]
        sel.sort(key=lambda r: x(r))
        ax.plot([x(r) for r in sel], [r[y] for r in sel], "o-", color=COLORS.get(method), label=method.upper())
    if logy:
        ax.set_yscale("log")
    if all(isinstance(x(r), int) for r in recs):
        from matplotlib.ticker import MaxNLocator
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig, ax


def fig12_chart(plt, data, summary):
    recs = sweep_records(data, "fig12")
    if not recs:
        return None
    fig, _ = line_chart(plt, recs, lambda r: r["refs"], "reference views", "Fig. 12: HRT PSNR vs references",
                        y="psnr_mean", ylabel=PSNR_LABEL, logy=False)
    return fig


def fig13_chart(plt, data, summary):
    recs = sweep_records(data, "fig13")
    if not recs:
        return None
    fig, ax = line_chart(plt, recs, lambda r: r["scene_params"]["shininess"], "shininess",
                         "Fig. 13: PSNR vs shininess (one sphere)", y="psnr_mean", ylabel=PSNR_LABEL, logy=False)
    ax.set_xscale("symlog", linthresh=8)
    return fig


def fig14_views_chart(plt, data, summary):
    recs = sweep_records(data, "fig14-views")
    if not recs:
        return None
    fig, _ = line_chart(plt, recs, lambda r: r["views"], "target views", "Fig. 14 (a): frame time vs views")
    return fig


def fig14_size_chart(plt, data, summary):
    recs = sweep_records(data, "fig14-size")
    if not recs:
        return None
    fig, ax = line_chart(plt, recs, lambda r: r["view_size"][0] * r["view_size"][1],
                         "target view pixels (W x H)", "Fig. 14 (b): frame time vs view size")
    ax.set_xscale("log")
    return fig


def fig14_refs_chart(plt, data, summary):
    recs = sweep_records(data, "fig14-refs")
    if not recs:
        return None
    rf = [r for r in recs if r["refs"] is not None]
    fig, ax = line_chart(plt, rf, lambda r: r["refs"], "reference views", "Fig. 14: frame time vs reference count")
    for r in recs:
        if r["method"] == "ecvir":
            ax.axhline(r["frame_ms"], color=COLORS["ecvir"], ls="--", lw=1, label="ECVIR")
    ax.legend(fontsize=8)
    return fig


def fig14_triangles_chart(plt, data, summary):
    recs = sweep_records(data, "fig14-triangles")
    if not recs:
        return None
    fig, ax = line_chart(plt, recs, lambda r: r["triangles"], "scene triangles (log)",
                         "Fig. 14: frame time vs scene triangles")
    ax.set_xscale("log")
    c = summary.get("crossover", {})
    if c.get("how") == "interpolated":
        ax.axvline(c["triangles"], color="k", ls=":", lw=1)
        ax.annotate(f"crossover ~{c['triangles']:,}", (c["triangles"], ax.get_ylim()[0]), fontsize=8,
                    xytext=(4, 8), textcoords="offset points")
    return fig


DRAW = {"speed-accuracy": speed_accuracy_chart, "table3": table3_chart, "table4": table4_chart,
        "fig10": fig10_chart, "fig12": fig12_chart, "fig13": fig13_chart, "fig14-views": fig14_views_chart,
        "fig14-size": fig14_size_chart, "fig14-refs": fig14_refs_chart, "fig14-triangles": fig14_triangles_chart}


def draw_charts(data: dict, out: Path) -> list[Path]:
    """Every chart whose data exist, as PNG files in ``out``; returns their paths."""
    plt = pyplot()
    summary = summarize(data)
    foot = machine_line(data)
    written = []
    for name, _ in CHARTS:
        fig = DRAW[name](plt, data, summary)
        if fig is None:
            continue
        fig.text(0.01, 0.005, foot, fontsize=6, color="0.4")
        path = Path(out) / f"{name}.png"
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        atomic_write_bytes(path, buf.getvalue())
        written.append(path)
    return written
