"""Values shared by Python and GLSL (passed as defines), and small GL helpers for the stages.

Every binding point, texture unit, workgroup size and limit is written once
here and reaches the shaders through :func:`defines`.
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager

import moderngl
import numpy as np

from .. import gl
from ..context import check_gl
from ..rig import FILLS, RESOLVES
from ..viewmap import EPS as PHASE_EPS

# shader storage buffer bindings
VIEW_BUFFER = 0
RANK_BUFFER = 1
REF_OF_RANK_BUFFER = 2
GROW_BUFFER = 3    # resolve_grow.comp -> resolve.comp: the trace's second round, its workgroups, pixels and first entry
STATS_BUFFER = 5
BOUNDS_BUFFER = 6
TRACE_LIST_BUFFER = 15   # (9..14: stages/trace.py's BVH and BRT buffers)
SLOT_MATERIAL_BUFFER = 16
SLOT_UV_BUFFER = 17
SHOWN_LIST_BUFFER = 18   # stages/shown.py: the dense pixels the panel shows
OVERFLOW_DISPATCH_BUFFER = 19   # resolve.comp -> holefill.comp HOLEFILL_OVERFLOW: its workgroups, 0 when nothing overflowed
FAR_DISPATCH_BUFFER = 20   # emptyrows.comp -> farwarp.comp: its workgroups, one per listed row
SURFACE_BLOCKS_BUFFER = 21   # shade_list.comp: the blocks of the shown list that show a surface ...
SURFACE_FLAGS_BUFFER = 22    # ... as edges.comp flags them, a uint per block
FREE_ROWS_BUFFER = 23   # freespace.comp: per dense row, the pixels proven free without a walk
FREE_OCTETS_BUFFER = 24   # ... the runs of 8 pixels (octets) holding pixels its test must visit ...
FREE_DISPATCH_BUFFER = 25   # ... and the workgroups over them, four octets each
FREE_RECTS_BUFFER = 29   # ... and per dense view the rectangles outside which no ray meets a surface (geometry.cover_rects)
FREE_COVER_BUFFER = 30   # ... those rectangles as a mask of each dense row's pixels
TRACE_OVERFLOW_BUFFER = 26   # past the trace list's capacity: the rows listed again (glsl/common_trace_overflow.glsl)
# image units
KEY_IMAGE = 0
LINK_IMAGE = 1
ATTRIBUTE_IMAGE = 3      # (2: stages/trace.py's BRT image)
SHOWN_IMAGE = 4          # stages/shown.py, while it is built
COLOR_IMAGE = 5          # shade_list.comp: the two-pass path's colour array
# texture units
UNIT_REF_DEPTH = 0
UNIT_REF_ATTRIBUTES = 1
UNIT_DENSE_KEYS = 3
UNIT_DENSE_LINKS = 4
UNIT_SHOWN = 2        # the shown-sample mask (stages/shown.py), read where the trace is listed
UNIT_VIEW_COLORS = 5
UNIT_DIFFUSE_MAP = 6   # a textured part's base colour (HAS_DIFFUSE_TEXTURE programs)
UNIT_REF_COLOR = 6  # DIBR: the shaded reference views
UNIT_DEPTH_BOUNDS = 6   # the free-space test's depth bounds (stages/dense.py: bound before its passes)
UNIT_SHOWN_LIST = 5     # the shown list, in the passes that run over it (stages/shown.py; they read no view colours)
UNIT_BVH_NODES = 5      # the BVH nodes, in the passes that trace (stages/trace.py SceneBVH; they read no view colours)
UNIT_MATERIALS = 24     # the scene's material table as texels (stages/geometry.py), where the index differs across lanes
UNIT_UNSEEN_BOXES = 7   # edges.comp (no phase tables there): the boxes rays may meet out of the bracketing references' frames (stages/resolve.py)
UNIT_HIT_TEXTURES = 8   # 8 .. 8 + HIT_TEXTURE_LIMIT - 1: the textures of traced hits (stages/trace.py)
HIT_TEXTURE_LIMIT = 16  # (GL guarantees 16 texture units to a compute shader; llvmpipe has 32)

REPROJECT_WG = (64, 1)
MAX_GROUPS = 65535     # GL_MAX_COMPUTE_WORK_GROUP_COUNT, the least a GL 4.3 implementation allows
SHOWN_PASSES = {"mark": 0, "list": 1}   # shown.comp's SHOWN_PASS values (stages/shown.py)
HOLEFILL_PASSES = {"rows": 0, "overflow": 1}   # holefill.comp's HOLEFILL_PASS values
# resolve.comp's RESOLVE_STEP values: size the dispatch, trace; past the capacity, size the
# listing's two more runs, and choose the rows listed again
RESOLVE_STEPS = {"size": 0, "rays": 1, "overflow": 2, "cut": 3}
GROW_STEPS = {"list": 0, "size": 1}   # resolve_grow.comp
# edges.comp's runs of the listing (its uniform ``listing``): every frame's; past the
# capacity, counting per row, then listing the rows chosen (glsl/common_trace_overflow.glsl)
TRACE_LISTINGS = {"first": 0, "count": 1, "again": 2}
EMPTYROWS_STEPS = {"mark": 0, "size": 1}   # emptyrows.comp's EMPTYROWS_STEP values: list the rows, size farwarp.comp's dispatch
FREE_SPACE_STEPS = {"rows": 0, "mark": 1, "size": 2, "pixels": 3, "all": 4}   # freespace.comp's FREE_SPACE_STEP values
EDGES_OVERS = {"all": 0, "shown": 1}     # edges.comp's EDGES_OVER values: every dense pixel, the shown list
# shade_list.comp's SHADE_LIST_STEP values: every shown pixel; list the flagged surface blocks;
# size the dispatch over them; the pixels of the surface blocks alone
SHADE_LIST_STEPS = {"shown": 0, "compact": 1, "size": 2, "blocks": 3}
SURFACE_BLOCK = 64   # shown-list entries per surface block (shade_list.comp: a workgroup each)
HOLEFILL_WG = 64
BOUNDS_BLOCK = 16  # reference columns per block minimum of the free-space test
BOUNDS_SUPER = 16  # blocks per super-block minimum (the walk's second level of skips)
MATERIAL_BITS = 30   # of a G-buffer attribute's z (common_gbuffer.glsl): the two above are refedges.comp's
MATERIAL_MASK = (1 << MATERIAL_BITS) - 1
EDGE_RIGHT_BIT = 1 << MATERIAL_BITS         # the pixel and its right neighbour are not one surface ...
EDGE_LEFT_BIT = 1 << (MATERIAL_BITS + 1)    # ... its left neighbour (refedges.comp)
assert MATERIAL_BITS + 2 <= 32
FREE_INF = 3.0e38  # the view depth the free-space test gives "nothing drawn"
FREE_SPACE_RANKS = 2  # references the free-space test asks per view: the bracketing pair (nearer first)
COVER_BOXES = 32     # boxes over the scene's triangles whose projections bound where rays can meet a surface (geometry.cover_rects)
COVER_MARGIN = 2     # pixels those rectangles reach past the projected boxes (rounding)
FREE_ROW_MARGIN = 2   # pixels by which freespace.comp's per-row proven spans keep clear of their bounds (rounding)
FREE_MARGIN = 0.01    # the free-space test's surface must lie this fraction behind the ray's farthest point in a column
VERIFY_FILL_MARGIN = 0.02   # a verified fill's stretch of the ray starts this fraction nearer than its sample (> FREE_MARGIN)
SURFACE_WALK_MARGIN = 0.012   # ... and a walked surface sample's (freespace.comp surface_walk: 2 % hid the knot's tube)
SURFACE_WALK_SLOPE = math.tan(math.radians(10.0))   # views this far from their nearer reference walk its surface samples
FILL_MODES = {name: i for i, name in enumerate(FILLS)}       # the shaders' FILL_MODE values
RESOLVE_MODES = {name: i for i, name in enumerate(RESOLVES)}  # the shaders' RESOLVE_MODE values
RESOLVE_WG = 64
SAME_SURFACE = 0.02  # relative depth difference under which two hole neighbours are one surface
CRACK_SURFACE = 0.1  # ... under which the two sides of a crack are one (possibly slanted) surface
STRETCH_MAX = 64     # target pixels apart that two neighbouring samples of a stretched surface may land
RESAMPLE_SAME_SURFACE = 0.05  # ... under which two adjacent reference pixels are resampled together

BARRIERS = {
    "image": moderngl.SHADER_IMAGE_ACCESS_BARRIER_BIT,
    "texture": moderngl.TEXTURE_FETCH_BARRIER_BIT,
    "buffer": moderngl.BUFFER_UPDATE_BARRIER_BIT,
    "storage": moderngl.SHADER_STORAGE_BARRIER_BIT,
    "framebuffer": moderngl.FRAMEBUFFER_BARRIER_BIT,
    "command": moderngl.COMMAND_BARRIER_BIT,
}


def defines(**extra) -> dict:
    """The defines every program gets, plus stage-specific ones."""
    d = {
        "VIEW_BUFFER": VIEW_BUFFER, "RANK_BUFFER": RANK_BUFFER, "REF_OF_RANK_BUFFER": REF_OF_RANK_BUFFER,
        "STATS_BUFFER": STATS_BUFFER, "BOUNDS_BUFFER": BOUNDS_BUFFER,
        "TRACE_LIST_BUFFER": TRACE_LIST_BUFFER, "SLOT_MATERIAL_BUFFER": SLOT_MATERIAL_BUFFER, "SLOT_UV_BUFFER": SLOT_UV_BUFFER,
        "ATTRIBUTE_IMAGE": ATTRIBUTE_IMAGE, "RESOLVE_FILL": RESOLVE_MODES["fill"], "RESOLVE_TRACE": RESOLVE_MODES["trace"], "KEY_IMAGE": KEY_IMAGE, "LINK_IMAGE": LINK_IMAGE,
        "UNIT_SHOWN": UNIT_SHOWN, "UNIT_MATERIALS": UNIT_MATERIALS, "UNIT_DEPTH_BOUNDS": UNIT_DEPTH_BOUNDS, "UNIT_UNSEEN_BOXES": UNIT_UNSEEN_BOXES, "UNIT_SHOWN_LIST": UNIT_SHOWN_LIST, "SHOWN_LIST_BUFFER": SHOWN_LIST_BUFFER, "OVERFLOW_DISPATCH_BUFFER": OVERFLOW_DISPATCH_BUFFER, "FAR_DISPATCH_BUFFER": FAR_DISPATCH_BUFFER,
        "SURFACE_BLOCKS_BUFFER": SURFACE_BLOCKS_BUFFER, "FREE_ROWS_BUFFER": FREE_ROWS_BUFFER, "FREE_OCTETS_BUFFER": FREE_OCTETS_BUFFER, "FREE_DISPATCH_BUFFER": FREE_DISPATCH_BUFFER, "FREE_RECTS_BUFFER": FREE_RECTS_BUFFER, "FREE_COVER_BUFFER": FREE_COVER_BUFFER,
        "FREE_SPACE_ROWS": FREE_SPACE_STEPS["rows"], "FREE_SPACE_MARK": FREE_SPACE_STEPS["mark"], "FREE_SPACE_SIZE": FREE_SPACE_STEPS["size"],
        "FREE_SPACE_PIXELS": FREE_SPACE_STEPS["pixels"], "FREE_SPACE_ALL": FREE_SPACE_STEPS["all"], "FREE_ROW_MARGIN": FREE_ROW_MARGIN, "SURFACE_FLAGS_BUFFER": SURFACE_FLAGS_BUFFER,
        "SURFACE_BLOCK": SURFACE_BLOCK, "SHADE_LIST_SHOWN": SHADE_LIST_STEPS["shown"],
        "SHADE_LIST_COMPACT": SHADE_LIST_STEPS["compact"], "SHADE_LIST_SIZE": SHADE_LIST_STEPS["size"],
        "SHADE_LIST_BLOCKS": SHADE_LIST_STEPS["blocks"], "SHADE_LIST_STEP": SHADE_LIST_STEPS["shown"],
        "EMPTYROWS_MARK": EMPTYROWS_STEPS["mark"], "EMPTYROWS_SIZE": EMPTYROWS_STEPS["size"], "EMPTYROWS_STEP": EMPTYROWS_STEPS["mark"], "COLOR_IMAGE": COLOR_IMAGE,
        "SHOWN_IMAGE": SHOWN_IMAGE, "SHOWN_MARK": SHOWN_PASSES["mark"], "SHOWN_LIST": SHOWN_PASSES["list"],
        "HOLEFILL_ROWS": HOLEFILL_PASSES["rows"], "HOLEFILL_OVERFLOW": HOLEFILL_PASSES["overflow"],
        "HOLEFILL_PASS": HOLEFILL_PASSES["rows"], "HOLE_LINKS": 1,
        "RESOLVE_SIZE": RESOLVE_STEPS["size"], "RESOLVE_RAYS": RESOLVE_STEPS["rays"], "MAX_GROUPS": MAX_GROUPS,
        "RESOLVE_OVERFLOW": RESOLVE_STEPS["overflow"], "RESOLVE_CUT": RESOLVE_STEPS["cut"], "GROW_LIST": GROW_STEPS["list"], "GROW_SIZE": GROW_STEPS["size"], "GROW_BUFFER": GROW_BUFFER, "TRACE_OVERFLOW_BUFFER": TRACE_OVERFLOW_BUFFER,
        "TRACE_LISTING_FIRST": TRACE_LISTINGS["first"], "TRACE_LISTING_COUNT": TRACE_LISTINGS["count"],
        "TRACE_LISTING_AGAIN": TRACE_LISTINGS["again"],
        "EDGES_ALL": EDGES_OVERS["all"], "EDGES_SHOWN": EDGES_OVERS["shown"], "EDGES_OVER": EDGES_OVERS["all"],
        "MATERIAL_MASK": f"{MATERIAL_MASK}u", "EDGE_LEFT_BIT": f"{EDGE_LEFT_BIT}u", "EDGE_RIGHT_BIT": f"{EDGE_RIGHT_BIT}u", "PHASE_EPS": float(PHASE_EPS), "FREE_INF": FREE_INF, "FREE_MARGIN": float(FREE_MARGIN), "VERIFY_FILL_MARGIN": float(VERIFY_FILL_MARGIN), "SURFACE_WALK_MARGIN": float(SURFACE_WALK_MARGIN),
        "FILL_LINEAR": FILL_MODES["linear"], "FILL_BACKGROUND": FILL_MODES["background"],
        "SAME_SURFACE": float(SAME_SURFACE), "STRETCH_MAX": STRETCH_MAX, "RESAMPLE_SAME_SURFACE": float(RESAMPLE_SAME_SURFACE),
    }
    d.update(extra)
    return d


def barrier(ctx, *kinds: str) -> None:
    """glMemoryBarrier for incoherent writes (image stores, atomics, SSBO writes)."""
    bits = 0
    for kind in kinds:
        bits |= BARRIERS[kind]
    ctx.memory_barrier(bits)


def storage_block_bytes(ctx) -> int:
    """The most bytes one storage block may hold on this GL (llvmpipe: 128 MiB)."""
    return int(ctx.info.get("GL_MAX_SHADER_STORAGE_BLOCK_SIZE", 1 << 27))


def storage_block_entries(ctx, header_bytes: int, entry_bytes: int) -> int:
    """Entries a storage-buffer list (a header, then the entries) holds at most: what the
    GL's storage-block size allows."""
    return (storage_block_bytes(ctx) - header_bytes) // entry_bytes


def whole_cover(views: int, view_size) -> np.ndarray:
    """(views, COVER_BOXES, 4) cover rectangles that are each view whole (no ray proven to
    meet nothing: the free-space walk tests every background sample)."""
    w, h = view_size
    return np.tile(np.array([0, 0, w - 1, h - 1], np.int32), (views, COVER_BOXES, 1))


def buffer_texture_texels(ctx) -> int:
    """Texels a buffer texture (gl.BufferTexture) may span: the GL's limit (65,536 where it
    reports none, GL's least; llvmpipe: 134 M)."""
    return int(ctx.info.get("GL_MAX_TEXTURE_BUFFER_SIZE", 1 << 16))


def set_uniform(prog, name: str, value) -> None:
    """Set a uniform if the program uses it (the linker drops unused ones)."""
    u = prog.get(name, None)
    if u is None:
        return
    if isinstance(value, np.ndarray):
        u.write(value.tobytes())
    else:
        u.value = value


def run_over_list(prog, count: int, wg: int) -> None:
    """Dispatch ``prog`` (local size ``wg``) with one invocation per entry of a list of
    ``count``: in rows of at most MAX_GROUPS workgroups, which the shader numbers with
    common_list_dispatch.glsl's list_invocation() (shade_list.comp, edges.comp)."""
    run_groups(prog, math.ceil(count / wg))


def groups_in_rows(groups: int) -> tuple[int, int, int]:
    """The dispatch size of ``groups`` workgroups in rows of at most MAX_GROUPS, as
    common_list_dispatch.glsl's in_rows writes it ((0, 1, 1) for none)."""
    gx = min(groups, MAX_GROUPS)
    return (gx, math.ceil(groups / gx) if groups else 1, 1)


def run_groups(prog, groups: int) -> None:
    """Dispatch ``groups`` workgroups of ``prog`` in rows of at most MAX_GROUPS (none for 0),
    as common_list_dispatch.glsl's in_rows sizes an indirect dispatch."""
    if groups:
        prog.run(*groups_in_rows(groups))


def set_matrix(prog, name: str, m: np.ndarray) -> None:
    """Upload a column-vector-convention numpy matrix (GLSL is column-major)."""
    set_uniform(prog, name, np.ascontiguousarray(m.T, dtype=np.float32))


def scene_defines(scene) -> dict:
    """Defines that depend on the scene (programs are cached per scene light count)."""
    return {"LIGHT_COUNT": len(scene.lights)}


def set_lights(prog, scene) -> None:
    n = len(scene.lights)
    pos = np.zeros((n, 4), dtype=np.float32)
    col = np.zeros((n, 4), dtype=np.float32)
    for i, light in enumerate(scene.lights):
        pos[i, :3] = light.position
        col[i, :3] = light.color
        col[i, 3] = light.ambient
    set_uniform(prog, "light_position", pos)
    set_uniform(prog, "light_color", col)


def set_camera(prog, cams) -> None:
    """Uniforms of common_camera.glsl from a CameraArray."""
    rig, cam = cams.rig, cams.camera
    set_uniform(prog, "n_views", rig.views)
    set_uniform(prog, "spacing", float(rig.spacing))
    set_uniform(prog, "zero_parallax", float(rig.zero_parallax))
    set_uniform(prog, "zpp_half", (float(cams.half_w), float(cams.half_h)))
    set_uniform(prog, "cam_position", tuple(float(v) for v in cams.position))
    set_uniform(prog, "cam_right", tuple(float(v) for v in cams.right))
    set_uniform(prog, "cam_up", tuple(float(v) for v in cams.up))
    set_uniform(prog, "cam_forward", tuple(float(v) for v in cams.forward))
    set_uniform(prog, "near_plane", float(cam.near))
    set_uniform(prog, "far_plane", float(cam.far))
    set_uniform(prog, "view_size", tuple(int(v) for v in rig.view_size))
    set_uniform(prog, "ref_size", tuple(int(v) for v in cams.ref_size))
    set_uniform(prog, "ref_guard", int(cams.guard))


class StageTimer:
    """Per-stage times, and a GL error check after each stage.

    ``times``: wall time on the CPU with ctx.finish() around each stage (what counts
    on llvmpipe, whose timer queries do not cover compute work). ``gpu_times``: on a
    GPU, also GL_TIME_ELAPSED queries read as 64-bit (moderngl reads them as 32-bit,
    which wraps at 4.29 s); empty on llvmpipe.
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self.times: dict[str, float] = {}
        self.gpu_times: dict[str, float] = {}
        self._query = None if "llvmpipe" in ctx.info.get("GL_RENDERER", "") else gl.TimeQuery()

    def reset(self):
        self.times = {}
        self.gpu_times = {}

    @contextmanager
    def stage(self, name: str):
        self.ctx.finish()
        t0 = time.perf_counter()
        if self._query is not None:
            self._query.begin()
        yield
        if self._query is not None:
            self._query.end()
        self.ctx.finish()
        self.times[name] = self.times.get(name, 0.0) + (time.perf_counter() - t0) * 1e3
        if self._query is not None:
            self.gpu_times[name] = self.gpu_times.get(name, 0.0) + self._query.result_ns() / 1e6
        check_gl(self.ctx, name)

    def release(self):
        if self._query is not None:
            self._query.release()
            self._query = None


def read_layers(tex, dtype, components: int) -> np.ndarray:
    """(layers, H, W, components) array of a texture array, rows top-down."""
    w, h, layers = tex.size
    data = np.frombuffer(tex.read(), dtype=dtype).reshape(layers, h, w, components)
    return data[:, ::-1]

