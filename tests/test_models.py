"""tools/fetch-models (with made-up files and tables, no network) and the real-model scenes of
scenes/models/, which must parse without the models (they are not in the repository)."""
from __future__ import annotations

import hashlib
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from hrtgl.errors import HrtglError
from hrtgl.scene import Material, SceneObject, load_scene

ROOT = Path(__file__).resolve().parent.parent
FETCH = ROOT / "tools" / "fetch-models"
TABLE = ROOT / "tools" / "models.toml"
MODEL_SCENES = sorted((ROOT / "scenes" / "models").glob("*.toml"))


def sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def fetch(*args):
    return subprocess.run([sys.executable, str(FETCH), *map(str, args)], capture_output=True, text=True, timeout=60)


def write_table(path: Path, entries) -> Path:
    text = ""
    for name, data, url in entries:
        text += (f'[[models]]\nfile = "{name}"\nurl = "{url}"\nbytes = {len(data)}\nsha256 = "{sha(data)}"\n'
                 'licence = "made up for the test"\n\n')
    path.write_text(text)
    return path


@pytest.fixture
def tiny(tmp_path):
    """A source folder with one made-up model, a table for it, an empty destination."""
    data = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    src = tmp_path / "src"
    src.mkdir()
    (src / "tri.obj").write_bytes(data)
    table = write_table(tmp_path / "models.toml", [("tri.obj", data, (src / "tri.obj").as_uri())])
    return data, src, table, tmp_path / "dest"


def test_fetch_from_folder_checks_and_skips(tiny):
    data, src, table, dest = tiny
    res = fetch("--table", table, "--dest", dest, "--from", src)
    assert res.returncode == 0, res.stderr
    assert "tri.obj: fetched" in res.stdout
    assert (dest / "tri.obj").read_bytes() == data
    assert [p.name for p in dest.iterdir()] == ["tri.obj"]   # no temporary file left behind
    before = (dest / "tri.obj").stat()
    res = fetch("--table", table, "--dest", dest, "--from", src, "tri.obj")
    assert res.returncode == 0, res.stderr
    assert "tri.obj: present, checksum ok (skipped)" in res.stdout
    after = (dest / "tri.obj").stat()
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)   # not rewritten


def test_fetch_refuses_a_checksum_mismatch(tiny):
    data, src, table, dest = tiny
    bad = data + b"# changed\n"
    (src / "tri.obj").write_bytes(bad)
    res = fetch("--table", table, "--dest", dest, "--from", src)
    assert res.returncode == 1
    line = res.stderr.splitlines()[0]
    assert line.startswith("fetch-models: error: tri.obj: sha256 mismatch")
    assert sha(data) in line and sha(bad) in line and "not written" in line
    assert not (dest / "tri.obj").exists()
    assert list(dest.iterdir()) == []


def test_fetch_replaces_a_bad_existing_file(tiny):
    data, src, table, dest = tiny
    dest.mkdir()
    (dest / "tri.obj").write_bytes(b"truncated")
    res = fetch("--table", table, "--dest", dest, "--from", src)
    assert res.returncode == 0, res.stderr
    assert "replaced a file with a wrong checksum" in res.stdout
    assert (dest / "tri.obj").read_bytes() == data


def test_fetch_one_line_errors(tiny, tmp_path):
    data, src, table, dest = tiny
    res = fetch("--table", table, "--dest", dest, "--from", src, "nope.obj")
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0
    assert "unknown model file 'nope.obj' (known: tri.obj)" in res.stderr
    res = fetch("--table", table, "--dest", dest, "--from", tmp_path / "missing")
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0
    assert "--from folder not found" in res.stderr
    res = fetch("--table", tmp_path / "no-table.toml", "--dest", dest)
    assert res.returncode == 2 and "model table not found" in res.stderr
    (src / "tri.obj").unlink()
    res = fetch("--table", table, "--dest", dest, "--from", src)
    assert res.returncode == 1 and "tri.obj: not in the --from folder" in res.stderr


def test_fetch_by_url(tiny, tmp_path):
    """The download path, through a file:// URL (urllib, as for the raw GitHub URLs)."""
    data, src, table, dest = tiny
    res = fetch("--table", table, "--dest", dest)
    assert res.returncode == 0, res.stderr
    assert (dest / "tri.obj").read_bytes() == data
    gone = write_table(tmp_path / "gone.toml", [("tri.obj", data, (tmp_path / "gone.obj").as_uri())])
    res = fetch("--table", gone, "--dest", tmp_path / "dest2")
    assert res.returncode == 1
    assert res.stderr.splitlines()[0].startswith("fetch-models: error: download failed: file://")


def test_models_table():
    """Every entry of tools/models.toml has a raw GitHub URL pinned to a commit, a size, a checksum, a licence."""
    models = tomllib.loads(TABLE.read_text())["models"]
    assert len(models) >= 6
    for m in models:
        assert m["url"].startswith("https://raw.githubusercontent.com/"), m
        assert len(m["url"].split("/")[5]) == 40, m   # owner/name/COMMIT/path
        assert m["url"].endswith("/" + m["file"]), m
        assert len(m["sha256"]) == 64 and m["bytes"] > 0 and m["licence"], m
    res = fetch("--list")
    assert res.returncode == 0 and len(res.stdout.splitlines()) == len(models)


def test_no_model_file_is_committed():
    names = {m["file"] for m in tomllib.loads(TABLE.read_text())["models"]}
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if tracked.returncode != 0:
        pytest.skip("not a git checkout")
    assert not names & {Path(p).name for p in tracked.stdout.splitlines()}


def test_model_scenes_parse_without_the_models():
    """load_scene does not open mesh files, so these parse whether or not tools/fetch-models ran; every mesh
    points into models/ at a file the fetch table knows."""
    assert len(MODEL_SCENES) >= 6
    known = {m["file"] for m in tomllib.loads(TABLE.read_text())["models"]}
    occluding = 0
    for path in MODEL_SCENES:
        scene = load_scene(path)
        meshes = [o.mesh for o in scene.objects if o.mesh is not None]
        assert meshes, path
        for mesh in meshes:
            assert mesh.parent == ROOT / "models" and mesh.name in known, (path, mesh)
        occluding += len(meshes) >= 2
    assert occluding >= 2   # scenes where one model hides another


@pytest.mark.skipif(not (ROOT / "models").is_dir(), reason="models/ not fetched (run tools/fetch-models)")
def test_model_scenes_build():
    """With the models fetched: every scene's meshes build, and each fits in the knot's frame (about 2 units)."""
    from hrtgl.meshes import build_mesh
    import numpy as np
    for path in MODEL_SCENES:
        scene = load_scene(path)
        for obj in scene.objects:
            if obj.mesh is None:
                continue
            if not obj.mesh.exists():
                pytest.skip(f"{obj.mesh.name} not fetched (run tools/fetch-models)")
            mesh = build_mesh(obj)
            m = obj.model_matrix()
            p = mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
            assert mesh.triangles > 0
            assert p[:, 1].min() == pytest.approx(-1.0, abs=1e-3), (path, obj.name)   # stands on the ground
            assert 0.5 < np.ptp(p, axis=0).max() < 3.5, (path, obj.name)


def test_tristrip_ply_is_a_clear_error(tmp_path):
    """Like models/igea.ply: a PLY whose faces are one tristrips element reads as a point cloud."""
    from hrtgl.meshes import build_mesh
    ply = tmp_path / "strip.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                   "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
                   "0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2 3\n")
    with pytest.raises(HrtglError, match=r"strip\.ply: mesh has no triangles \(object 'strip'\)$"):
        build_mesh(SceneObject("strip", None, (), ply, Material()))
