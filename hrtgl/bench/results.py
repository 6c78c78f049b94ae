"""``<out>/results.json``: the measurements, the sweeps that asked for them and the runs;
and what the tables and charts show of them (summaries, the crossover, Pareto fronts)."""
from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from ..errors import HrtglError
from ..output import prepare_out_dir, write_json

FORMAT = "hrtgl-bench/1"
RESULTS = "results.json"


class Results:
    """``<out>/results.json``: every measurement, the sweeps that asked for them, the runs."""

    def __init__(self, out: Path, force: bool = False):
        self.out = prepare_out_dir(out)
        self.path = self.out / RESULTS
        self.data = {"format": FORMAT, "runs": [], "sweeps": {}, "records": {}}
        if self.path.exists() and not force:
            try:
                data = json.loads(self.path.read_text())
            except (OSError, ValueError) as exc:
                raise HrtglError(f"{self.path}: not a readable results file ({exc}); use --force to start "
                                 "a new one") from None
            if data.get("format") != FORMAT:
                raise HrtglError(f"{self.path}: format {data.get('format')!r}, expected {FORMAT!r}; use --force "
                                 "to start a new one")
            self.data = data

    @property
    def records(self) -> dict:
        return self.data["records"]

    def reusable(self, key: str, renderer: str, frames: int) -> bool:
        """Kept from an earlier run: same GL renderer, at least as many timed frames. Records
        keep their commit (the tables list every commit they come from); --force re-measures."""
        rec = self.records.get(key)
        return rec is not None and rec.get("renderer") == renderer and rec.get("frames", 0) >= frames

    def put(self, record: dict) -> None:
        self.records[record["key"]] = record
        self.save()

    def save(self) -> None:
        write_json(self.path, self.data)


def sweep_records(data: dict, name: str) -> list[dict]:
    sw = data.get("sweeps", {}).get(name)
    if not sw:
        return []
    return [data["records"][k] for k in sw["keys"] if k in data["records"]]


def by_scene(recs: list[dict]) -> dict[str, list[dict]]:
    """The records of each scene, scenes in their first record's order."""
    out: dict[str, list[dict]] = {}
    for r in recs:
        out.setdefault(r["scene"], []).append(r)
    return out


def crossover(points: list[tuple[int, float, float]]):
    """Triangle count where HRT becomes faster than ECVIR, from (triangles, hrt_ms, ecvir_ms)
    sorted by triangles: log-log interpolation of the ECVIR/HRT ratio through 1.
    Returns (triangles or None, how: 'below-range' | 'interpolated' | 'never')."""
    pts = sorted(p for p in points if p[1] > 0 and p[2] > 0)
    if not pts:
        return None, "never"
    ratios = [math.log(e / h) for _, h, e in pts]
    if ratios[0] >= 0 and all(r >= 0 for r in ratios):
        return pts[0][0], "below-range"
    for i in range(len(pts) - 1, 0, -1):   # the last crossing from slower to faster
        if ratios[i] >= 0 > ratios[i - 1]:
            t0, t1 = math.log(pts[i - 1][0]), math.log(pts[i][0])
            f = (0 - ratios[i - 1]) / (ratios[i] - ratios[i - 1])
            return int(round(math.exp(t0 + f * (t1 - t0)))), "interpolated"
    return None, "never"


def pareto(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats (time lower or equal and PSNR higher or
    equal, one strictly), sorted by time."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], -points[i][1]))
    front, best = [], -math.inf
    for i in order:
        if points[i][1] > best:
            front.append(i)
            best = points[i][1]
    return front


def summarize(data: dict) -> dict:
    """The numbers the README quotes, from the records of each sweep."""
    out: dict = {}
    recs = sweep_records(data, "table3")
    if recs:
        rows = []
        for scene, of_scene in by_scene(recs).items():
            row = {"scene": scene}
            for r in of_scene:
                row["triangles"] = r["triangles"]
                row[f"{r['method']}_ms"] = r["frame_ms"]
                if "psnr_mean" in r:
                    row[f"{r['method']}_psnr"] = r["psnr_mean"]
                row.setdefault("runs", set()).add(r["run"])
            if row.get("hrt_ms") and row.get("ecvir_ms"):
                row["speedup_hrt_over_ecvir"] = row["ecvir_ms"] / row["hrt_ms"]
            row["same_run"] = len(row.pop("runs")) == 1
            rows.append(row)
        out["table3"] = rows
    recs = [r for r in sweep_records(data, "table4") if r["method"] == "hrt"]
    if recs:
        out["table4"] = [{"scene": r["scene"], "triangles": r["triangles"], "frame_ms": r["frame_ms"],
                          **r["stages_ms"], "dense_ms": r.get("dense_ms"), "floor_ms": r.get("floor_ms"),
                          "dense_floor_ratio": r.get("dense_floor_ratio")} for r in recs]
    recs = sweep_records(data, "fig10")
    if recs:
        rows = []
        for scene, of_scene in by_scene(recs).items():
            row = {"scene": scene, **{r["method"]: r["psnr_mean"] for r in of_scene if "psnr_mean" in r}}
            if "hrt" in row and "dibr" in row:
                row["hrt_minus_dibr"] = row["hrt"] - row["dibr"]
            rows.append(row)
        out["fig10"] = rows
    recs = sweep_records(data, "fig12")
    if recs:
        out["fig12"] = [{"refs": r["refs"], "psnr": r.get("psnr_mean"), "frame_ms": r["frame_ms"]}
                        for r in sorted(recs, key=lambda r: r["refs"])]
    recs = sweep_records(data, "fig13")
    if recs:
        rows = {}
        for r in recs:
            s = r["scene_params"]["shininess"]
            rows.setdefault(s, {"shininess": s})[r["method"]] = r.get("psnr_mean")
        for row in rows.values():
            if row.get("hrt") is not None and row.get("dibr") is not None:
                row["hrt_minus_dibr"] = row["hrt"] - row["dibr"]
        out["fig13"] = [rows[k] for k in sorted(rows)]
        hi = [row["hrt_minus_dibr"] for row in out["fig13"] if row["shininess"] >= 32 and "hrt_minus_dibr" in row]
        zero = [row["hrt_minus_dibr"] for row in out["fig13"] if row["shininess"] == 0 and "hrt_minus_dibr" in row]
        out["shininess_delta"] = {"at_0": zero[0] if zero else None,
                                  "min_at_32_up": min(hi) if hi else None,
                                  "mean_at_32_up": sum(hi) / len(hi) if hi else None}
    for name, x in (("fig14-views", "views"), ("fig14-size", "view_size"), ("fig14-refs", "refs")):
        recs = sweep_records(data, name)
        if recs:
            out[name] = [{x: r[x], "method": r["method"], "frame_ms": r["frame_ms"], "psnr": r.get("psnr_mean")}
                         for r in recs]
    recs = sweep_records(data, "fig14-triangles")
    if recs:
        hrt = {r["triangles"]: r["frame_ms"] for r in recs if r["method"] == "hrt"}
        ecvir = {r["triangles"]: r["frame_ms"] for r in recs if r["method"] == "ecvir"}
        pts = [(t, hrt[t], ecvir[t]) for t in sorted(hrt) if t in ecvir]
        tri, how = crossover(pts)
        out["fig14-triangles"] = [{"triangles": t, "hrt_ms": h, "ecvir_ms": e, "speedup": e / h} for t, h, e in pts]
        out["crossover"] = {"triangles": tri, "how": how}
    ratios = [r["dense_floor_ratio"] for r in data["records"].values() if r.get("dense_floor_ratio")]
    if ratios:
        base = [r for r in sweep_records(data, "table4") if r.get("dense_floor_ratio")]
        out["dense_floor_ratio"] = {"median_all": statistics.median(ratios),
                                    "base_rig": statistics.median(r["dense_floor_ratio"] for r in base) if base else None}
    return out


def machine_line(data: dict) -> str:
    runs = data.get("runs", [])
    recs = list(data.get("records", {}).values())
    renderer = recs[-1]["renderer"] if recs else (runs[-1]["renderer"] if runs else "?")
    cpus = recs[-1]["cpu_count"] if recs else (runs[-1]["cpu_count"] if runs else "?")
    commits = sorted({f"{r['commit']}{'+dirty' if r.get('dirty') else ''}" for r in recs if r.get("commit")})
    return f"{renderer}, {cpus} CPUs, commit {', '.join(commits) or '?'}"
