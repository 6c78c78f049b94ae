"""The command line, as a user runs it (subprocesses, from another folder)."""
import json
import os
import subprocess
import sys

import numpy as np
from PIL import Image

from helpers import SCENES


def hrtgl(*args, cwd):
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return subprocess.run([sys.executable, "-m", "hrtgl", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env=env)


def test_render_outputs_and_force(tmp_path):
    out = tmp_path / "o"
    args = ["render", SCENES / "knot.toml", "--display", "test-small", "--out", out, "--save-views",
            "--frames", "2", "--views", "8"]
    res = hrtgl(*args, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[0] == str(out / "panel_0001.png")
    assert "ms per stage: gbuffer" in res.stdout
    panel = np.asarray(Image.open(out / "panel_0000.png"))
    assert panel.shape == (288, 384, 3)
    quilt = np.asarray(Image.open(out / "knot_0000_qs2x4a1.3333.png"))
    assert quilt.shape == (4 * 192, 2 * 256, 3)
    record = json.loads((out / "render.json").read_text())
    assert record["rig"]["views"] == 8 and len(record["frames"]) == 2
    # the commit of the checkout the installed package came from (tools/setup records it)
    if (SCENES.parent / ".git").exists():
        head = subprocess.run(["git", "-C", str(SCENES.parent), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
        assert record["commit"] in (head, f"{head}+uncommitted"), (record["commit"], head)
    assert "llvmpipe" in record["renderer"] or record["renderer"]
    stages = set(record["frames"][0]["timings_ms"])
    assert stages >= {"gbuffer", "reproject", "holefill"}
    # the panel pass ('auto' by default) is fused or shade-then-interleave
    assert ("shade_interleave" in stages) == (record["panel_path"] == "fused")
    assert ({"shade", "interleave"} <= stages) == (record["panel_path"] == "two-pass")
    # a second run refuses to overwrite, in one line, exit status 2
    again = hrtgl(*args, cwd=tmp_path)
    assert again.returncode == 2
    assert again.stderr.count("\n") == 1 and "exists" in again.stderr and "--force" in again.stderr
    assert hrtgl(*args, "--force", cwd=tmp_path).returncode == 0


def test_compare_json(tmp_path):
    res = hrtgl("compare", SCENES / "knot.toml", "--display", "test-small", "--views", "8", "--json",
                tmp_path / "c.json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    data = json.loads((tmp_path / "c.json").read_text())
    frame = data["frames"][0]
    assert len(frame["psnr"]) == 8 and frame["mean_psnr"] > 30 and frame["unfilled"] == 0
    assert frame["nonfinite"] == 0
    assert "mean PSNR" in res.stdout


def test_bad_input_one_line(tmp_path):
    for args, needle in [
        (["render", tmp_path / "none.toml"], "scene file not found"),
        (["render", SCENES / "knot.toml", "--views", "0"], "--views: '0' must be at least 1"),
        (["render", SCENES / "knot.toml", "--view-size", "big"], "is not WIDTHxHEIGHT"),
        (["render", SCENES / "knot.toml", "--display", "nope"], "unknown display profile 'nope'"),
        (["render", SCENES / "knot.toml", "--display", "test-small", "--refs", "20"], "refs = 20"),
    ]:
        res = hrtgl(*args, cwd=tmp_path)
        assert res.returncode == 2, (args, res.stderr)
        assert res.stderr.count("\n") == 1 and needle in res.stderr, res.stderr
        assert "Traceback" not in res.stderr


def test_installed_package_is_complete():
    """Every subpackage of the source tree is listed in setup.cfg (a plain pip install ships it)."""
    import configparser
    from helpers import ROOT
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    listed = set(cfg["options"]["packages"].split())
    found = {".".join(p.relative_to(ROOT).parts[:-1]) for p in (ROOT / "hrtgl").rglob("__init__.py")}
    assert found <= listed, found - listed
    assert "hrtgl._glsl" in listed and cfg["options"]["package_dir"].split() == ["hrtgl._glsl", "=", "glsl"]


def test_render_and_batch_take_the_same_options():
    """render and batch share their options (commands/common.py: add_batch_args); only the
    frame range's form, batch's scheduling and nothing else differ."""
    from hrtgl.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices

    def options(name):
        return {s for a in sub[name]._actions for s in a.option_strings}
    assert options("batch") - options("render") == {"--scheduler", "--workers"}
    assert options("render") - options("batch") == set()
