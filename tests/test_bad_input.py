"""Bad input, table-driven: every case ends in one line naming the file, key or value and
what is allowed, exit status 2, no traceback (unless --debug), and never a hang.

Most cases run in-process through hrtgl.cli.main (each subprocess that renders would
start llvmpipe); a few run as real subprocesses with a timeout. Cases already covered
by test_scene.py / test_display.py / test_cli.py (unknown [camera] key, fov 0 and 180,
fov as a string, far < near, primitive radius, unknown primitive, short and >1 diffuse,
zero_parallax <= near and refs > views in [rig], missing scene file, TOML syntax, panel
width 0 and 99999, negative period, unknown [lens] key, unknown profile, --views 0,
--view-size big, --refs 20) are not repeated here.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from helpers import MINIMAL_SCENE, ROOT, SCENES, cli_in_child, run_main, unprivileged
from hrtgl import meshes
from hrtgl.cli import main
from hrtgl.errors import HrtglError

SMALL = ["--display", "test-small", "--views", "4", "--view-size", "64x48"]
ICO = 'primitive = "icosphere"\nparams = { radius = 1.0, subdivisions = 3 }'
PROFILE = (ROOT / "hrtgl" / "displays" / "test-small.toml").read_text()
TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


@pytest.fixture(autouse=True)
def never_hang():
    """An in-process case that hangs fails after 60 s instead of blocking the suite."""
    def expired(*_):
        raise TimeoutError("bad-input case did not finish within 60 s")
    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(60)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def scene_file(tmp: Path, old: str | None = None, new: str = "", extra: str = "", files=None) -> Path:
    """MINIMAL_SCENE with one edit (old -> new) and extra text appended; files: {name: bytes|str}."""
    text = MINIMAL_SCENE
    if old is not None:
        assert old in text, old
        text = text.replace(old, new, 1)
    for name, content in (files or {}).items():
        path = tmp / name
        path.write_bytes(content if isinstance(content, bytes) else content.encode())
    path = tmp / "scene.toml"
    path.write_text(text + extra)
    return path


def mesh_scene(tmp: Path, content, name: str = "m.obj") -> Path:
    return scene_file(tmp, ICO, f'mesh = "{name}"', files={name: content} if content is not None else None)


def profile_file(tmp: Path, old: str, new: str) -> Path:
    assert old in PROFILE, old
    path = tmp / "profile.toml"
    path.write_text(PROFILE.replace(old, new, 1))
    return path


def render(tmp: Path, scene: Path, *extra) -> list:
    return ["render", scene, *SMALL, "--out", tmp / "out", *extra]


@dataclass
class Case:
    id: str
    argv: object                 # tmp -> argv
    needles: tuple               # substrings of the one error line (besides 'error:')
    file: bool = True            # the line names the file given


S = scene_file
CASES = [
    # ---------------------------------------------------------------- scene TOML
    Case("scene-syntax-unclosed-string", lambda t: render(t, S(t, "[camera]", '[camera]\nname = "x')),
         ("TOML syntax error",)),
    Case("scene-not-utf8", lambda t: render(t, _raw(t, b"name = '\xff\xfe'\n")), ("not UTF-8 text",)),
    Case("scene-is-folder", lambda t: render(t, t), ("scene path is not a file",)),
    Case("scene-unknown-top-key", lambda t: render(t, S(t, "[camera]", "colour = 1\n[camera]")),
         ("top level: unknown key 'colour'", "allowed:")),
    Case("scene-unknown-object-key", lambda t: render(t, S(t, ICO, ICO + "\ncolor = [1, 0, 0]")),
         ("[objects[0]]: unknown key 'color'",)),
    Case("scene-unknown-material-key", lambda t: render(t, S(t, "diffuse = [0.8, 0.4, 0.2]", "shine = 3.0")),
         ("[objects[0].material]: unknown key 'shine'",)),
    Case("scene-position-not-array", lambda t: render(t, S(t, "position = [0.0, 0.0, 5.0]", "position = 5.0")),
         ("[camera] position = 5.0: must be an array of 3 numbers",)),
    Case("scene-position-nan", lambda t: render(t, S(t, "position = [0.0, 0.0, 5.0]", "position = [nan, 0.0, 5.0]")),
         ("[camera] position", "must be finite numbers")),
    Case("scene-light-inf", lambda t: render(t, S(t, "position = [3.0, 3.0, 5.0]", "position = [inf, 3.0, 5.0]")),
         ("[lights[0]] position", "must be finite numbers")),
    Case("scene-position-huge", lambda t: render(t, S(t, "position = [0.0, 0.0, 5.0]", "position = [0.0, 0.0, 1e30]")),
         ("[camera] position", "each component must be in [-1e+15, 1e+15]")),
    Case("scene-near-equals-far", lambda t: render(t, S(t, "far = 50.0", "far = 0.5")),
         ("[camera] far = 0.5: must be greater than near (0.5)",)),
    Case("scene-near-zero", lambda t: render(t, S(t, "near = 0.5", "near = 0.0")), ("[camera] near = 0.0: must be > 0",)),
    Case("scene-far-over-near-ratio", lambda t: render(t, S(t, "far = 50.0", "far = 1e12")),
         ("[camera] far = 1000000000000.0: far / near must be at most 1e9",)),
    Case("scene-fov-negative", lambda t: render(t, S(t, "fov_y = 40.0", "fov_y = -10.0")),
         ("[camera] fov_y = -10.0: must be > 0 and < 180",)),
    Case("scene-fov-200", lambda t: render(t, S(t, "fov_y = 40.0", "fov_y = 200.0")),
         ("[camera] fov_y = 200.0: must be > 0 and < 180",)),
    Case("scene-fov-tiny", lambda t: render(t, S(t, "fov_y = 40.0", "fov_y = 1e-9")),
         ("[camera] fov_y = 1e-09: must be at least 0.01 degrees",)),
    Case("scene-target-is-position", lambda t: render(t, S(t, "target = [0.0, 0.0, 0.0]", "target = [0.0, 0.0, 5.0]")),
         ("[camera] target", "must differ from position")),
    Case("scene-up-parallel", lambda t: render(t, S(t, "[camera]", "[camera]\nup = [0.0, 0.0, 1.0]")),
         ("[camera] up = [0.0, 0.0, 1.0]: must not be parallel",)),
    Case("scene-no-camera", lambda t: render(t, S(t, "[camera]", "[camerra]")),
         ("top level camera: required table is missing",)),
    Case("scene-no-lights", lambda t: render(t, S(t, "[[lights]]\nposition = [3.0, 3.0, 5.0]", "")),
         ("top level lights: at least one [[lights]] table is required",)),
    Case("scene-nine-lights", lambda t: render(t, S(t, extra="".join(
        f"\n[[lights]]\nposition = [{i}.0, 1.0, 1.0]\n" for i in range(8)))),
         ("[[lights]]: 9 lights, at most 8 are supported",)),
    Case("scene-both-primitive-and-mesh", lambda t: render(t, S(t, ICO, ICO + '\nmesh = "m.obj"')),
         ("[objects[0]]: give exactly one of 'primitive' or 'mesh'",)),
    Case("scene-subdivisions-range", lambda t: render(t, S(t, "subdivisions = 3", "subdivisions = 40")),
         ("[objects[0].params] subdivisions = 40: must be >= 0 and <= 7",)),
    Case("scene-params-wrong-type", lambda t: render(t, S(t, "subdivisions = 3", "subdivisions = 3.5")),
         ("[objects[0].params] subdivisions = 3.5: must be an integer, got float",)),
    Case("scene-primitive-too-many-triangles", lambda t: render(t, S(t, ICO, 'primitive = "city"\n'
                                                                      'params = { blocks = 400, floors = 400 }')),
         ("[objects[0].params]: city with these params makes about 3,072,320,000 triangles; at most 50,000,000",)),
    Case("scene-mesh-with-params", lambda t: render(t, S(t, 'primitive = "icosphere"', 'mesh = "m.obj"',
                                                         files={"m.obj": TRI})),
         ("[objects[0]] params", "only primitives take params")),
    Case("scene-mesh-suffix", lambda t: render(t, mesh_scene(t, TRI, "m.txt")),
         ("[objects[0]] mesh = 'm.txt': must be a mesh file ending in .obj",)),
    Case("scene-shininess-negative", lambda t: render(t, S(t, "diffuse = [0.8, 0.4, 0.2]", "shininess = -1.0")),
         ("[objects[0].material] shininess = -1.0: must be >= 0 and <= 10000",)),
    Case("scene-shininess-over-float16", lambda t: render(t, S(t, "diffuse = [0.8, 0.4, 0.2]", "shininess = 1e5")),
         ("[objects[0].material] shininess = 100000.0: must be >= 0 and <= 10000",)),
    Case("scene-shininess-flushes-to-zero", lambda t: render(t, S(t, "diffuse = [0.8, 0.4, 0.2]", "shininess = 1e-8")),
         ("shininess = 1e-08: must be 0 (no specular term) or in [0.001, 10000]",)),
    Case("scene-scale-zero", lambda t: render(t, S(t, ICO, ICO + "\nscale = 0.0")),
         ("[objects[0]] scale = 0.0: must be > 0",)),
    Case("scene-animation-axis-zero", lambda t: render(t, S(t, extra="\n[animation]\naxis = [0.0, 0.0, 0.0]\n")),
         ("[animation] axis = [0.0, 0.0, 0.0]: must not be the zero vector",)),
    Case("scene-animation-frames-zero", lambda t: render(t, S(t, extra="\n[animation]\nframes = 0\n")),
         ("[animation] frames = 0: must be >= 1",)),
    Case("scene-background-length", lambda t: render(t, S(t, "[camera]", "background = [0.1, 0.2]\n[camera]")),
         ("top level background = [0.1, 0.2]: must be an array of 3 numbers",)),
    Case("scene-all-behind-camera", lambda t: render(t, S(t, "target = [0.0, 0.0, 0.0]",
                                                          "target = [0.0, 0.0, 10.0]")),
         ("nothing to render", "behind the camera", "[camera] position, target")),
    Case("scene-all-beyond-far", lambda t: render(t, S(t, "far = 50.0", "far = 2.0")),
         ("nothing to render", "beyond the far plane (far = 2)")),
    Case("scene-all-outside-fov", lambda t: render(t, S(t, "target = [0.0, 0.0, 0.0]", "target = [-10.0, 0.0, 5.0]")),
         ("nothing to render", "outside the field of view")),
    Case("scene-world-coordinates-huge", lambda t: render(t, S(t, "radius = 1.0, subdivisions = 3",
                                                               "radius = 1e6, subdivisions = 1 }\nscale = 1e9\n"
                                                               "translate = [1e14, 0.0, 0.0]\n#")),
         ("world coordinates of the objects reach 1.1e+15; at most 1e+15",)),
    # ---------------------------------------------------------------- mesh files
    Case("mesh-missing", lambda t: render(t, mesh_scene(t, None)), ("m.obj: mesh file not found (object 'object0')",)),
    Case("mesh-is-folder", lambda t: render(t, _folder_mesh(t)), ("m.obj: mesh path is not a file",)),
    Case("mesh-empty-file", lambda t: render(t, mesh_scene(t, b"")), ("m.obj: mesh file is empty",)),
    Case("mesh-no-triangles", lambda t: render(t, mesh_scene(t, "v 0 0 0\nv 1 0 0\n")), ("m.obj: mesh has no triangles",)),
    Case("mesh-garbage", lambda t: render(t, mesh_scene(t, b"\x00\x01garbage\xff" * 10)), ("m.obj: cannot read mesh: the file is neither a binary mesh nor UTF-8 text",)),
    Case("mesh-nan-vertex", lambda t: render(t, mesh_scene(t, TRI.replace("v 1 0 0", "v nan 0 0"))),
         ("m.obj: 1 vertices are NaN or infinite",)),
    Case("mesh-inf-vertex", lambda t: render(t, mesh_scene(t, TRI.replace("v 1 0 0", "v 1 inf 0"))),
         ("m.obj: 1 vertices are NaN or infinite",)),
    Case("mesh-huge-vertex", lambda t: render(t, mesh_scene(t, TRI.replace("v 1 0 0", "v 1e30 0 0"))),
         ("m.obj: vertex coordinates up to 1e+30; at most 1e+18",)),
    Case("mesh-degenerate-faces", lambda t: render(t, mesh_scene(t, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n")),
         ("m.obj: every triangle is degenerate (zero area)",)),
    Case("mesh-index-out-of-range", lambda t: render(t, mesh_scene(t, TRI.replace("f 1 2 3", "f 1 2 9"))),
         ("m.obj: cannot read mesh: index 8 is out of bounds",)),
    Case("mesh-ply-header-lies", lambda t: render(t, mesh_scene(t, b"ply\nformat binary_little_endian 1.0\n"
                                                               b"element vertex 1000000000\nproperty float x\n"
                                                               b"property float y\nproperty float z\nend_header\n\0\0",
                                                               "m.ply")),
         ("m.ply: cannot read mesh: PLY is unexpected length",)),
    Case("mesh-off-header-lies", lambda t: render(t, mesh_scene(t, "OFF\n1000000000 1000000000 0\n0 0 0\n", "m.off")),
         ("m.off: cannot read mesh:",)),
    Case("mesh-obj-vertex-two-numbers", lambda t: render(t, mesh_scene(t, TRI.replace("v 1 0 0", "v 1 0"))),
         ("m.obj: line 2: a vertex ('v') needs 3 numbers: 'v 1 0'",)),
    Case("mesh-obj-face-two-indices", lambda t: render(t, mesh_scene(t, TRI + "f 1 2\n")),
         ("m.obj: line 5: a face ('f') needs 3 or more vertex indices", "'f 1 2'")),
    Case("mesh-obj-vertex-not-a-number", lambda t: render(t, mesh_scene(t, TRI.replace("v 1 0 0", "v 1,5 0 0"))),
         ("m.obj: line 2: a vertex ('v') needs 3 numbers: 'v 1,5 0 0'",)),
    Case("mesh-obj-cut-before-faces", lambda t: render(t, mesh_scene(t, "v 0 0 0\nv 1 0 0\nv 0 1")),
         ("m.obj: the file ends mid-line, in line 3 ('v 0 1'): truncated? no face comes before it",)),
    Case("mesh-gltf-buffer-missing", lambda t: render(t, _gltf_scene(t, drop="gltf_buffer_0.bin")),
         ("m.gltf: buffer 0 'gltf_buffer_0.bin' is missing: looked for", "gltf_buffer_0.bin")),
    Case("mesh-gltf-buffer-short", lambda t: render(t, _gltf_scene(t, cut="gltf_buffer_1.bin")),
         ("m.gltf: buffer 1 'gltf_buffer_1.bin'", "has 50 bytes, the glTF says 96 (truncated?)")),
    Case("mesh-gltf-image-missing", lambda t: render(t, _gltf_scene(t, image="wood grain.png")),
         ("m.gltf: image 0 'wood%20grain.png' is missing: looked for", "wood grain.png")),
    Case("mesh-gltf-json-cut", lambda t: render(t, _gltf_scene(t, cut="m.gltf")),
         ("m.gltf: the glTF JSON ends early, at byte 300", "truncated?")),
    Case("mesh-glb-cut", lambda t: render(t, mesh_scene(t, _box_glb()[:400], "m.glb")),
         ("m.glb: the file ends at byte 400, its header gives", "(truncated?)")),
    # ---------------------------------------------------------------- rig
    Case("rig-views-zero", lambda t: render(t, S(t, "[[lights]]", "[rig]\nviews = 0\n[[lights]]")),
         ("[rig] views = 0: must be >= 1 and <= 2048",)),
    Case("rig-views-beyond-layers", lambda t: render(t, S(t, "[[lights]]", "[rig]\nviews = 4096\n[[lights]]")),
         ("[rig] views = 4096: must be >= 1 and <= 2048",)),
    Case("cli-views-beyond-layers", lambda t: render(t, S(t), "--views", "2049"),
         ("views = 2049: must be in 1..2048 (the GL texture-array layer limit)",), file=False),
    Case("cli-views-beyond-memory", lambda t: render(t, S(t), "--views", "2048", "--view-size", "1024x768"),
         ("views = 2048 at 1024x768", "2 GiB texture limit; at most 682 views"), file=False),
    Case("cli-gbuffer-beyond-memory", lambda t: render(t, S(t), "--views", "2", "--refs", "2", "--view-size", "8192x8000"),
         ("2 references of 8194x8000", "over the 2 GiB texture limit: use --resolve fill, fewer or smaller views"),
         file=False),
    Case("rig-refs-zero", lambda t: render(t, S(t, "[[lights]]", "[rig]\nrefs = 0\n[[lights]]")),
         ("[rig] refs = 0: must be >= 1 and <= 64",)),
    Case("cli-refs-zero", lambda t: render(t, S(t), "--refs", "0"), ("--refs: '0' must be at least 1",), file=False),
    Case("cli-refs-over-views", lambda t: render(t, S(t), "--refs", "6"),
         ("refs = 6: must be in 1..4 (at most views = 4)",), file=False),
    Case("rig-angle-negative", lambda t: render(t, S(t, "[[lights]]", "[rig]\nviewing_angle = -5.0\n[[lights]]")),
         ("[rig] viewing_angle = -5.0: must be >= 0 and < 180",)),
    Case("rig-angle-180", lambda t: render(t, S(t, "[[lights]]", "[rig]\nviewing_angle = 180.0\n[[lights]]")),
         ("[rig] viewing_angle = 180.0: must be >= 0 and < 180",)),
    Case("cli-angle-190", lambda t: render(t, S(t), "--viewing-angle", "190"),
         ("viewing_angle = 190: must be in [0, 180) degrees",), file=False),
    Case("cli-angle-inf", lambda t: render(t, S(t), "--viewing-angle", "inf"),
         ("--viewing-angle: 'inf' must be finite",), file=False),
    Case("cli-zero-parallax-at-near", lambda t: render(t, S(t), "--zero-parallax", "0.5"),
         ("zero_parallax = 0.5: must be greater than the near plane (0.5)",), file=False),
    Case("cli-zero-parallax-nan", lambda t: render(t, S(t), "--zero-parallax", "nan"),
         ("--zero-parallax: 'nan' must be finite",), file=False),
    Case("rig-angle-and-spacing", lambda t: render(t, S(t, "[[lights]]", "[rig]\nviewing_angle = 10.0\nspacing = 0.1\n"
                                                                          "[[lights]]")),
         ("[rig] spacing = 0.1: give either viewing_angle or spacing, not both",)),
    Case("rig-view-size", lambda t: render(t, S(t, "[[lights]]", "[rig]\nview_size = [8, 8]\n[[lights]]")),
         ("[rig] view_size = [8, 8]: must be [width, height], integers in 16..16384",)),
    Case("cli-view-size-small", lambda t: render(t, S(t), "--view-size", "8x8"),
         ("--view-size: '8x8': each side must be in 16..16384",), file=False),
    # ---------------------------------------------------------------- display profiles
    Case("display-panel-beyond-texture", lambda t: render(t, S(t), "--display", profile_file(t, "width = 384", "width = 32768")),
         ("profile.toml: [panel] width = 32768: must be >= 1 and <= 16384",)),
    Case("display-period-zero", lambda t: render(t, S(t), "--display",
                                                 profile_file(t, "period_subpixels = 4.0", "period_subpixels = 0.0")),
         ("profile.toml: [lens] period_subpixels = 0.0: must be > 0",)),
    Case("display-slant-over-period", lambda t: render(t, S(t), "--display",
                                                       profile_file(t, "slant_subpixels_per_row = 0.25",
                                                                    "slant_subpixels_per_row = 5.0")),
         ("profile.toml: [lens] slant_subpixels_per_row = 5.0: lens shift per row must be smaller than the period",)),
    Case("display-slant-degenerate", lambda t: render(t, S(t), "--display",
                                                      profile_file(t, "slant_subpixels_per_row = 0.25",
                                                                   "slant_subpixels_per_row = 0.0"), "--views", "16"),
         ("profile.toml: display 'test-small': lens period 4 and slant 0 leave 12 of 16 views without subpixels",)),
    Case("display-no-lens", lambda t: render(t, S(t), "--display", profile_file(t, "[lens]", "[lenz]")),
         ("profile.toml: top level lens: required table is missing",)),
    Case("display-count-zero", lambda t: render(t, S(t), "--display", profile_file(t, "count = 16", "count = 0")),
         ("profile.toml: [views] count = 0: must be >= 1 and <= 2048",)),
    Case("display-missing-file", lambda t: render(t, S(t), "--display", t / "nope.toml"),
         ("nope.toml: display profile file not found",)),
    # ---------------------------------------------------------------- CLI values and outputs
    Case("cli-frames-zero", lambda t: render(t, S(t), "--frames", "0"), ("--frames: '0' must be at least 1",), file=False),
    Case("cli-views-not-int", lambda t: render(t, S(t), "--views", "many"), ("--views: 'many' is not an integer",), file=False),
    Case("cli-fill-unknown", lambda t: render(t, S(t), "--fill", "nearest"), ("--fill: invalid choice: 'nearest'",), file=False),
    Case("cli-method-unknown", lambda t: render(t, S(t), "--method", "magic"), ("method 'magic': must be one of",), file=False),
    Case("cli-unknown-flag", lambda t: render(t, S(t), "--colour"), ("unrecognized arguments: --colour",), file=False),
    Case("cli-resume-and-force", lambda t: render(t, S(t), "--resume", "--force"),
         ("--resume and --force: give one",), file=False),
    Case("out-is-a-file", lambda t: ["render", S(t), *SMALL, "--out", _touch(t / "taken")],
         ("taken: output path exists and is not a folder",), file=False),
    Case("out-under-a-file", lambda t: ["render", S(t), *SMALL, "--out", _touch(t / "taken") / "sub"],
         ("taken/sub: cannot create output folder: Not a directory",), file=False),
    Case("out-unwritable-sys", lambda t: ["render", S(t), *SMALL, "--out", "/sys/hrtgl-out"],
         ("/sys/hrtgl-out: cannot create output folder (permission denied)",), file=False),
    Case("out-exists-without-force", lambda t: ["render", S(t), *SMALL, "--out", _existing_out(t)],
         ("render.json exists", "use --force to overwrite, or --resume"), file=False),
    Case("compare-json-exists", lambda t: ["compare", S(t), *SMALL, "--json", _touch(t / "c.json")],
         ("c.json exists; use --force to overwrite",), file=False),
]


def _raw(tmp: Path, data: bytes) -> Path:
    path = tmp / "scene.toml"
    path.write_bytes(data)
    return path


def _touch(path: Path) -> Path:
    path.write_text("x")
    return path


def _folder_mesh(tmp: Path) -> Path:
    (tmp / "m.obj").mkdir()
    return scene_file(tmp, ICO, 'mesh = "m.obj"')


def _box_files() -> dict:
    """A box as glTF: m.gltf and its two external buffers (indices 144 bytes, positions 96)."""
    import trimesh
    files = trimesh.exchange.gltf.export_gltf(trimesh.Scene(trimesh.creation.box()))
    files["m.gltf"] = files.pop("model.gltf")
    return files


def _box_glb() -> bytes:
    import trimesh
    return trimesh.exchange.gltf.export_glb(trimesh.Scene(trimesh.creation.box()))


def _gltf_scene(tmp: Path, drop: str | None = None, cut: str | None = None, image: str | None = None) -> Path:
    """A glTF box with one file missing (``drop``), cut to its first bytes (``cut``: a buffer to
    50, the JSON to 300), or naming an image file that is not there (``image``, URI-escaped)."""
    files = _box_files()
    if image is not None:
        doc = json.loads(files["m.gltf"])
        doc["images"] = [{"uri": image.replace(" ", "%20")}]
        files["m.gltf"] = json.dumps(doc).encode()
    for name, data in files.items():
        if name != drop:
            (tmp / name).write_bytes(data[:50 if name.endswith(".bin") else 300] if name == cut else data)
    return scene_file(tmp, ICO, 'mesh = "m.gltf"')


def _existing_out(tmp: Path) -> Path:
    out = tmp / "out"
    out.mkdir()
    (out / "render.json").write_text("{}")
    return out


def test_enough_distinct_cases():
    ids = [c.id for c in CASES]
    assert len(set(ids)) == len(ids) and len(ids) >= 40
    # docs/reliability.md says how many there are
    import re
    text = (ROOT / "docs" / "reliability.md").read_text()
    assert re.search(r"holds (\d+) table-driven", text).group(1) == str(len(ids))


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case, tmp_path, capsys):
    if case.id == "out-unwritable-sys" and not Path("/sys").is_dir():
        pytest.skip("no /sys")
    argv = case.argv(tmp_path)
    rc, err = run_main(argv, capsys)
    assert rc == 2, (rc, err)
    assert err.endswith("\n") and err.count("\n") == 1, err          # exactly one line
    assert "error:" in err and "Traceback" not in err, err
    for needle in case.needles:
        assert needle in err, (needle, err)
    if case.file:   # the line names the file that holds the bad value
        named = [str(a) for a in argv if isinstance(a, Path) and a.suffix in (".toml", ".obj", ".ply", ".off", ".txt")]
        named += [str(tmp_path / f) for f in ("m.gltf", "m.glb") if (tmp_path / f).exists()]
        assert any(Path(n).name in err for n in named) or str(tmp_path) in err, err
    assert not (tmp_path / "out" / "render.json").exists() or case.id == "out-exists-without-force"
    # a failed command removes the output folder it created and left empty (this one existed)
    assert not (tmp_path / "out").exists() or case.id == "out-exists-without-force", case.id


def test_debug_shows_traceback(tmp_path, capsys):
    """--debug re-raises the error (the traceback) instead of the one line."""
    argv = render(tmp_path, scene_file(tmp_path, "far = 50.0", "far = 0.25"), "--debug")
    with pytest.raises(HrtglError, match=r"far = 0.25: must be greater than near"):
        main([str(a) for a in argv])


def test_repaired_not_refused(tmp_path):
    """Zero-length normals and some degenerate faces are repaired, not refused: the mesh
    loads with unit normals on every vertex and without the zero-area triangles."""
    from hrtgl import procedural
    from hrtgl.scene import load_scene
    obj = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nvn 0 0 0\nvn 0 0 0\nvn 0 0 0\nvn 0 0 0\n"
           "f 1//1 2//2 3//3\nf 1//1 2//2 4//4\nf 3 3 3\n")
    mesh = meshes.build_mesh(load_scene(mesh_scene(tmp_path, obj)).objects[0])
    assert mesh.triangles == 1
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)
    # a generator's zero and NaN normals are replaced by smooth ones
    v, f, n = procedural.plane((1.0, 1.0))
    n = n.copy()
    n[0] = 0.0
    n[1] = np.nan
    gens = dict(procedural.GENERATORS, plane=lambda size: (v, f, n))
    scene = load_scene(scene_file(tmp_path, ICO, 'primitive = "plane"'))
    import unittest.mock
    with unittest.mock.patch.dict(procedural.GENERATORS, gens):
        mesh = meshes.build_mesh(scene.objects[0])
    assert np.all(np.isfinite(mesh.normals)) and np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)


# ---------------------------------------------------------------- real subprocesses


def hrtgl_subprocess(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT))   # the sources under test
    return subprocess.run([sys.executable, "-m", "hrtgl", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=120, env=env)


def test_subprocess_cases(tmp_path):
    """A few cases as a user meets them: exit status 2, one line on stderr, no traceback."""
    nan_mesh = tmp_path / "nan"
    nan_mesh.mkdir()
    syntax = tmp_path / "syntax"
    syntax.mkdir()
    for argv, needle in [
        (render(syntax, scene_file(syntax, "[camera]", "[camera")), "TOML syntax error"),
        (render(nan_mesh, mesh_scene(nan_mesh, TRI.replace("v 0 1 0", "v 0 nan 0"))), "vertices are NaN or infinite"),
        (render(tmp_path, SCENES / "knot.toml", "--refs", "9"), "refs = 9: must be in 1..4"),
    ]:
        res = hrtgl_subprocess(*argv, cwd=tmp_path)
        assert res.returncode == 2, (argv, res.stderr)
        assert res.stderr.count("\n") == 1 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
    res = hrtgl_subprocess(*render(syntax, syntax / "scene.toml", "--debug"), cwd=tmp_path)
    assert res.returncode == 1 and "Traceback" in res.stderr and "TOML syntax error" in res.stderr


# ---------------------------------------------------------------- bounded mesh parsing


def obj_grid(path: Path, n: int) -> Path:
    """An n x n vertex grid as OBJ text (2 (n-1)^2 triangles)."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i[:-1, :-1] * n + j[:-1, :-1]).ravel() + 1
    faces = np.r_[np.c_[a, a + 1, a + n], np.c_[a + 1, a + n + 1, a + n]]
    with open(path, "w") as f:
        f.writelines(f"v {x} {y} 0\n" for x, y in zip(i.ravel(), j.ravel()))
        f.writelines(f"f {p} {q} {r}\n" for p, q, r in faces)
    return path


def test_mesh_limits_are_clear_errors(tmp_path, monkeypatch):
    """A crafted file over the triangle and size caps; a parser that hangs or eats memory
    (inherited by the forked child) ends in one clear line, in bounded time."""
    import time
    import trimesh
    grid = obj_grid(tmp_path / "grid.obj", 40)           # 3,042 triangles
    v, f = meshes.parse_mesh_file(grid)
    assert f.shape == (3042, 3) and v.shape == (1600, 3)
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 1000)
    with pytest.raises(HrtglError, match=r"grid.obj: 3,042 triangles, at most 1,000 are supported"):
        meshes.parse_mesh_file(grid)
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 1024)
    scene = mesh_scene(tmp_path, grid.read_bytes(), "big.obj")
    from hrtgl.scene import load_scene
    with pytest.raises(HrtglError, match=r"big.obj: mesh file is [0-9,]+ bytes, over the 1,024-byte limit"):
        meshes.build_mesh(load_scene(scene).objects[0])

    def hang(*args, **kwargs):
        while True:
            pass
    monkeypatch.setattr(trimesh, "load", hang)
    t0 = time.monotonic()
    with pytest.raises(HrtglError, match=r"grid.obj: parsing the mesh took longer than the 0.5 s limit"):
        meshes.parse_mesh_file(grid, seconds=0.5)
    assert time.monotonic() - t0 < 30   # bounded (generous: the machine is shared)

    def hog(*args, **kwargs):
        blocks = []
        while True:
            blocks.append(np.ones(1 << 23))   # 64 MiB at a time, never returned
    monkeypatch.setattr(trimesh, "load", hog)
    with pytest.raises(HrtglError, match=r"grid.obj: parsing needs more than the 256 MiB memory limit"):
        meshes.parse_mesh_file(grid, memory=256 << 20)


# ---------------------------------------------------------------- unreadable files (also as root)


@pytest.fixture
def shared_tmp():
    """A folder that uid nobody can enter (pytest's tmp_path is root-only)."""
    path = Path(tempfile.mkdtemp(prefix="hrtgl-perm-"))
    path.chmod(0o755)
    yield path
    for p in sorted(path.rglob("*"), reverse=True):
        p.chmod(0o755) if p.is_dir() else None
    import shutil
    shutil.rmtree(path)


def mesh_error_in_child(scene: Path) -> dict:
    from hrtgl.scene import load_scene
    try:
        meshes.build_mesh(load_scene(scene).objects[0])
    except HrtglError as exc:
        return {"error": str(exc)}
    return {"error": None}


def test_unreadable_files(shared_tmp):
    scene = mesh_scene(shared_tmp, TRI)
    scene.chmod(0o644)
    (shared_tmp / "m.obj").chmod(0)
    res = unprivileged(lambda: mesh_error_in_child(scene))     # (the CLI would start GL before the meshes)
    assert res["error"] == f"{shared_tmp / 'm.obj'}: mesh file is not readable (permission denied)", res
    scene.chmod(0)
    res = unprivileged(lambda: cli_in_child(render(shared_tmp, scene)))
    assert res.get("rc") == 2 and "scene.toml: scene file is not readable (permission denied)" in res["err"], res


# ---------------------------------------------------------------- damaged but renderable; output folders


def test_obj_cut_mid_line_renders_with_one_warning(tmp_path, capsys):
    """An OBJ truncated mid-line (here inside its last face) renders what comes before, with one
    warning line naming the file and the line; render.json records it; --quiet silences it."""
    quad = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"
    scene = mesh_scene(tmp_path, quad[:-5])                     # the file ends in 'f 2'
    rc, err = run_main(render(tmp_path, scene), capsys)
    assert rc == 0 and err.count("\n") == 1 and err.startswith("hrtgl: warning: "), err
    assert "m.obj: the file ends mid-line, in line 6 ('f 2'): truncated? that line is left out" in err, err
    assert "the 1 triangle read is rendered" in err
    assert json.loads((tmp_path / "out" / "render.json").read_text())["warnings"] == [err[len("hrtgl: warning: "):-1]]
    rc, err = run_main(render(tmp_path, scene, "--force", "--quiet"), capsys)
    assert rc == 0 and err == ""
    # ends without a newline in a line that is whole: kept, and said
    obj = meshes.build_mesh(load_scene_file(mesh_scene(tmp_path, quad[:-1])).objects[0])
    assert obj.triangles == 2 and len(obj.warnings) == 1 and "ends without a newline, in line 6 ('f 2 4 3')" in \
        obj.warnings[0]
    assert meshes.build_mesh(load_scene_file(mesh_scene(tmp_path, quad)).objects[0]).warnings == ()


def test_obj_missing_material_files_warn(tmp_path):
    """A missing material library or texture is named with the path looked at; the scene's own
    [objects.material] replaces the file's materials, so then nothing is said."""
    obj = "mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl wood\nf 1/1 2/2 3/3\n"
    (tmp_path / "m.obj").write_text(obj)
    own = scene_file(tmp_path, ICO, 'mesh = "m.obj"')               # MINIMAL_SCENE gives a material
    text = own.read_text()
    assert "[objects.material]\ndiffuse = [0.8, 0.4, 0.2]\n" in text
    plain = tmp_path / "plain.toml"
    plain.write_text(text.replace("[objects.material]\ndiffuse = [0.8, 0.4, 0.2]\n", ""))
    scene = load_scene_file(plain)
    got = meshes.build_mesh(scene.objects[0]).warnings
    assert got == (f"{tmp_path / 'm.obj'}: material library 'lib.mtl' is missing (looked for {tmp_path / 'lib.mtl'}); "
                   "its materials and textures are left out",)
    (tmp_path / "lib.mtl").write_text("newmtl wood\nKd 1 1 1\nmap_Kd -s 1 1 1 grain.png\n")
    got = meshes.build_mesh(scene.objects[0]).warnings
    assert len(got) == 1 and f"texture 'grain.png' of material 'wood' (lib.mtl) is missing (looked for " \
        f"{tmp_path / 'grain.png'})" in got[0], got
    own = load_scene_file(own)
    assert own.objects[0].material_given and meshes.build_mesh(own.objects[0]).warnings == ()


def load_scene_file(path):
    from hrtgl.scene import load_scene
    return load_scene(path)


def test_failed_command_removes_only_the_empty_folders_it_made(tmp_path, capsys):
    bad = scene_file(tmp_path, "far = 50.0", "far = 2.0")          # nothing to render: fails in the renderer
    made = tmp_path / "new" / "deeper" / "out"
    rc, _ = run_main(["render", bad, *SMALL, "--out", made], capsys)
    assert rc == 2 and not (tmp_path / "new").exists()              # every folder it made, removed
    (tmp_path / "there").mkdir()
    rc, _ = run_main(["render", bad, *SMALL, "--out", tmp_path / "there" / "out"], capsys)
    assert rc == 2 and (tmp_path / "there").is_dir() and not (tmp_path / "there" / "out").exists()
    rc, _ = run_main(["render", bad, *SMALL, "--out", tmp_path / "there"], capsys)
    assert rc == 2 and (tmp_path / "there").is_dir()                # existed before: kept, though empty
    full = tmp_path / "full"
    rc, _ = run_main(["render", SCENES / "knot.toml", *SMALL, "--out", full], capsys)
    assert rc == 0 and (full / "render.json").exists()
    rc, _ = run_main(["render", bad, *SMALL, "--out", full, "--force"], capsys)
    assert rc == 2 and (full / "render.json").exists()              # has content: kept
