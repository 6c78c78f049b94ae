"""BRT's stages: the scene's BVHs on the GPU (built once per scene) and the ray-tracing
compute pass (glsl/brt.comp) that fills the panel, every view, or a buffer of hits.

The constants shared with the shader (bindings, workgroup size, leaf size, stack depth,
mode numbers) are written here once and reach it as defines.
"""
from __future__ import annotations

import math

import moderngl
import numpy as np

from .. import bvh as bvh_mod
from ..errors import HrtglError
from ..gl import GL_RGBA32UI, BufferTexture, release_framebuffer
from .common import (HIT_TEXTURE_LIMIT, SLOT_MATERIAL_BUFFER, SLOT_UV_BUFFER, UNIT_BVH_NODES, UNIT_HIT_TEXTURES,
                     buffer_texture_texels, defines, set_camera, set_lights, set_uniform, storage_block_bytes)

# shader storage bindings, clear of common.py's (0..5, with room for more)
BVH_TRIANGLE_BUFFER = 9
BVH_NORMAL_BUFFER = 10
BRT_GROUP_BUFFER = 12
BRT_RAY_BUFFER = 13
BRT_HIT_BUFFER = 14
BVH_TRIANGLE_HI_BUFFER = 27   # the triangles and normals past the first storage block (glsl/common_bvh.glsl)
BVH_NORMAL_HI_BUFFER = 28
TRIANGLE_BYTES = 48           # a triangle's record (v0, e1, e2) and its normals' (n0, n1, n2): three vec4 each
BRT_IMAGE = 2                 # image unit of the panel / view image
MODES = {"panel": 0, "views": 1, "rays": 2}
TRACE_WG = (8, 8)             # a tile of pixels: neighbouring rays walk the same nodes
RAYS_WG = 64
BARY_SLACK = 1e-6             # barycentric slack that closes the cracks of shared edges
TIE_NEAR = 0.02               # barycentric: a ray this near an edge (inside or out) is decided as the rasterizer would
TIE_PENDING = 2               # such hits kept per ray until its traversal ends (common_bvh.glsl: pend0, pend1)
SUBPIXEL = 256                # the rasterizer's vertex grid, steps per pixel (llvmpipe: 8 bits)
TIE_MARGIN = 1.0 / 512.0      # pixels: an edge this near a pixel centre (half the snapping grid) is tested on the snapped grid
FLAT_EDGE_COVERS_ABOVE = 1    # its tie rule (window y up): a horizontal edge covers a centre on it when the triangle lies above
BOX_PAD = 1e-6                # node boxes grow by this times the mesh's largest coordinate
CHUNK = 1 << 20               # invocations per dispatch (a GPU watchdog never sees a minutes-long one)
GROUP_FLOATS = 52             # std430 Group: 3 mat4, ivec4


def motion_groups(scene) -> list[list[int]]:
    """Objects that move together: those the turntable turns, and the others. Each group
    shares one transform per frame (the turntable's, or none) on top of the objects' own
    model matrices, so one BVH per group serves every frame."""
    moving = [i for i, o in enumerate(scene.objects) if o.animated and scene.turntable is not None]
    fixed = [i for i in range(len(scene.objects)) if i not in moving]
    return [g for g in (moving, fixed) if g]


class SceneBVH:
    """The scene's BVHs on the GPU, one per motion group, built once per scene: each
    group's triangles are put through their objects' model matrices (in float64), so a
    frame only changes the group transforms (the turntable). Storage buffers: nodes (read
    through an RGBA32UI buffer texture, two texels a node), triangles (v0, e1, e2),
    per-triangle vertex normals (n0.w: the object index) and the per-frame group records;
    and what the hits are made of (glsl/common_hit_surface.glsl): each slot's
    material-table index and texture coordinates, the geometry's material table and its
    first HIT_TEXTURE_LIMIT textures (traced hits on later ones get no texture colour
    from here)."""

    def __init__(self, ctx, scene, geometry):
        self.ctx = ctx
        self.scene = scene
        self.geometry = geometry
        meshes = geometry.meshes
        self.groups = motion_groups(scene)
        node_parts, tri_parts, normal_parts = [], [], []
        self.roots, self.slot_object, self.slot_triangle = [], [], []
        self.depth = 0
        nodes = slots = 0
        for group in self.groups:
            pos, idx, nrm, obj_of, tri_of = [], [], [], [], []
            base = 0
            for i in group:
                m = scene.objects[i].model_matrix()
                mesh = meshes[i]
                pos.append(mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3])
                # the rasterizer's normal_matrix * normal, before interpolation (unnormalized)
                nrm.append(mesh.normals.astype(np.float64) @ np.linalg.inv(m[:3, :3]))
                idx.append(mesh.indices.astype(np.int64) + base)
                obj_of.append(np.full(mesh.triangles, i))
                tri_of.append(np.arange(mesh.triangles))
                base += len(mesh.positions)
            pos = np.concatenate(pos).astype(np.float32)
            nrm = np.concatenate(nrm).astype(np.float32)
            idx, obj_of, tri_of = np.concatenate(idx), np.concatenate(obj_of), np.concatenate(tri_of)
            b = bvh_mod.build(pos, idx)
            idx = idx[b.order]
            pad = np.float32(BOX_PAD * max(1.0, float(np.abs(pos).max())))
            rec = np.zeros((b.nodes, 8), dtype=np.float32)
            rec[:, 0:3] = b.lo - pad
            rec[:, 4:7] = b.hi + pad
            first = np.where(b.count > 0, b.first + slots, b.first + nodes).astype(np.int32)
            rec[:, 3] = first.view(np.float32)
            rec[:, 7] = b.count.astype(np.int32).view(np.float32)
            node_parts.append(rec)
            v0, v1, v2 = pos[idx[:, 0]], pos[idx[:, 1]], pos[idx[:, 2]]
            tris = np.zeros((len(idx), 3, 4), dtype=np.float32)
            tris[:, 0, :3], tris[:, 1, :3], tris[:, 2, :3] = v0, v1 - v0, v2 - v0
            tri_parts.append(tris)
            normals = np.zeros((len(idx), 3, 4), dtype=np.float32)
            for k in range(3):
                normals[:, k, :3] = nrm[idx[:, k]]
            normals[:, 0, 3] = obj_of[b.order].astype(np.int32).view(np.float32)
            normal_parts.append(normals)
            self.roots.append(nodes)
            self.slot_object.append(obj_of[b.order])
            self.slot_triangle.append(tri_of[b.order])
            self.depth = max(self.depth, b.depth)
            nodes += b.nodes
            slots += len(idx)
        self.slot_object = np.concatenate(self.slot_object)
        self.slot_triangle = np.concatenate(self.slot_triangle)
        self.node_count, self.triangle_count = nodes, slots
        limit = storage_block_bytes(ctx)
        # the triangles and normals take two storage blocks where one cannot hold them (the
        # GL may cap a block at 128 MiB, llvmpipe does: about 2.8 M triangles); the nodes
        # are texels of a buffer texture, which has its own limit
        per_block = limit // TRIANGLE_BYTES
        if slots > 2 * per_block:
            raise HrtglError(f"scene '{scene.name}': BRT's BVH has {slots} triangles, over the {2 * per_block} "
                             f"that two of this GL's {limit / 2**20:.0f} MiB storage blocks hold")
        self.split_slot = per_block if slots > per_block else 0   # slots in the first block (0: one block)
        texels = buffer_texture_texels(ctx)
        if 2 * nodes > texels:
            raise HrtglError(f"scene '{scene.name}': BRT's BVH has {nodes} nodes, over this GL's buffer-texture "
                             f"limit of {texels // 2} ({slots} triangles)")
        nodes_array = np.concatenate(node_parts)
        self.nodes = ctx.buffer(nodes_array.tobytes())
        self.node_texture = BufferTexture(self.nodes, GL_RGBA32UI)   # two texels a node (glsl/common_bvh.glsl)
        triangles, normals = np.concatenate(tri_parts), np.concatenate(normal_parts)
        cut = self.split_slot or slots
        self.triangles = ctx.buffer(triangles[:cut].tobytes())
        self.normals = ctx.buffer(normals[:cut].tobytes())
        self.triangles_hi = ctx.buffer(triangles[cut:].tobytes()) if self.split_slot else None
        self.normals_hi = ctx.buffer(normals[cut:].tobytes()) if self.split_slot else None
        slot_materials = geometry.triangle_materials(self.slot_object, self.slot_triangle)
        self.slot_materials = ctx.buffer(slot_materials.astype(np.int32).tobytes())
        units = int(ctx.info.get("GL_MAX_COMPUTE_TEXTURE_IMAGE_UNITS", 16)) - UNIT_HIT_TEXTURES
        self.textures = len(geometry.texture_keys)
        self.hit_textures = max(0, min(self.textures, HIT_TEXTURE_LIMIT, units))
        slot_uvs = geometry.triangle_uvs(self.slot_object, self.slot_triangle) if self.hit_textures else None
        if slot_uvs is not None and slot_uvs.nbytes > limit:
            raise HrtglError(f"scene '{scene.name}': the texture coordinates of its {slots} traced triangles need "
                             f"{slot_uvs.nbytes / 2**20:.0f} MiB, over this GL's {limit / 2**20:.0f} MiB storage-block limit")
        self.slot_uvs = ctx.buffer(slot_uvs.tobytes()) if slot_uvs is not None else None
        self.group_buffer = ctx.buffer(reserve=len(self.groups) * GROUP_FLOATS * 4)
        self.frame = None

    def defines(self) -> dict:
        return {"UNIT_BVH_NODES": UNIT_BVH_NODES, "BVH_TRIANGLE_BUFFER": BVH_TRIANGLE_BUFFER,
                "BVH_NORMAL_BUFFER": BVH_NORMAL_BUFFER, "HIT_TEXTURES": self.hit_textures,
                "BVH_SPLIT_SLOT": self.split_slot, "BVH_TRIANGLE_HI_BUFFER": BVH_TRIANGLE_HI_BUFFER,
                "BVH_NORMAL_HI_BUFFER": BVH_NORMAL_HI_BUFFER,
                "TEXTURES_PAST_BOUND": int(self.textures > self.hit_textures),
                "BRT_GROUP_BUFFER": BRT_GROUP_BUFFER, "BRT_RAY_BUFFER": BRT_RAY_BUFFER,
                "BRT_HIT_BUFFER": BRT_HIT_BUFFER, "BRT_IMAGE": BRT_IMAGE,
                "BRT_PANEL": MODES["panel"], "BRT_VIEWS": MODES["views"], "BRT_RAYS": MODES["rays"],
                "BVH_MAX_LEAF": bvh_mod.MAX_LEAF, "STACK_DEPTH": max(1, self.depth),
                "GROUP_COUNT": len(self.groups), "BARY_SLACK": float(BARY_SLACK),
                "TIE_NEAR": float(TIE_NEAR), "TIE_PENDING": TIE_PENDING,
                "SUBPIXEL": SUBPIXEL, "TIE_MARGIN": float(TIE_MARGIN), "FLAT_EDGE_COVERS_ABOVE": FLAT_EDGE_COVERS_ABOVE}

    def group_matrix(self, group: list[int], frame: int) -> np.ndarray:
        """The transform a group's (model-transformed) triangles get at a frame."""
        objs = [self.scene.objects[i] for i in group]
        g = self.scene.object_matrix(objs[0], frame) @ np.linalg.inv(objs[0].model_matrix())
        for o in objs[1:]:
            if not np.allclose(self.scene.object_matrix(o, frame), g @ o.model_matrix(), rtol=1e-9, atol=1e-9):
                raise HrtglError(f"scene '{self.scene.name}': object '{o.name}' does not move with its group "
                                 f"at frame {frame}; BRT needs one transform per motion group")
        return g

    def group_records(self, frame: int) -> np.ndarray:
        """(groups, GROUP_FLOATS) float32: the std430 Group records of a frame."""
        out = np.zeros((len(self.groups), GROUP_FLOATS), dtype=np.float32)
        for k, group in enumerate(self.groups):
            g = self.group_matrix(group, frame)
            normal = np.eye(4)
            normal[:3, :3] = np.linalg.inv(g[:3, :3]).T
            out[k, 0:16] = np.linalg.inv(g).T.ravel()      # column-major
            out[k, 16:32] = normal.T.ravel()
            out[k, 32:48] = g.T.ravel()                     # group -> world (raster_covers)
            info = np.array([self.roots[k], int(np.linalg.det(g[:3, :3]) < 0), 0, 0], dtype=np.int32)
            out[k, 48:52] = info.view(np.float32)
        return out

    def set_frame(self, frame: int) -> None:
        """Upload the group transforms of a frame (cheap; only when the frame changes)."""
        if frame != self.frame:
            self.group_buffer.write(self.group_records(frame).tobytes())
            self.frame = frame

    def bind(self, prog) -> None:
        """Bind the buffers and the hit textures for ``prog`` (a program of this BVH's defines)."""
        self.node_texture.use(UNIT_BVH_NODES)
        self.triangles.bind_to_storage_buffer(BVH_TRIANGLE_BUFFER)
        self.normals.bind_to_storage_buffer(BVH_NORMAL_BUFFER)
        if self.split_slot:
            self.triangles_hi.bind_to_storage_buffer(BVH_TRIANGLE_HI_BUFFER)
            self.normals_hi.bind_to_storage_buffer(BVH_NORMAL_HI_BUFFER)
        self.group_buffer.bind_to_storage_buffer(BRT_GROUP_BUFFER)
        self.slot_materials.bind_to_storage_buffer(SLOT_MATERIAL_BUFFER)
        self.geometry.bind_materials()
        if self.hit_textures:
            self.slot_uvs.bind_to_storage_buffer(SLOT_UV_BUFFER)
            units = [UNIT_HIT_TEXTURES + k for k in range(self.hit_textures)]
            for k, unit in enumerate(units):
                self.geometry.texture(k).use(unit)
            set_uniform(prog, "hit_textures", units if len(units) > 1 else units[0])

    def release(self):
        for name in ("node_texture", "nodes", "triangles", "normals", "triangles_hi", "normals_hi", "group_buffer",
                     "slot_materials", "slot_uvs"):
            buf = getattr(self, name, None)
            if buf is not None:
                buf.release()
                setattr(self, name, None)


class RayTracer:
    """The BRT compute pass in one mode: 'panel' (into a panel-sized RGBA8 texture, then
    blitted into the output framebuffer), 'views' (an RGBA8 array, one layer per view) or
    'rays' (a buffer of rays -> a buffer of hits)."""

    def __init__(self, ctx, programs, bvh: SceneBVH, mode: str, scene_defs: dict, size=None, layers: int = 1):
        self.ctx = ctx
        self.programs = programs
        self.bvh = bvh
        self.mode = mode
        wg = (RAYS_WG, 1) if mode == "rays" else TRACE_WG
        self.wg = wg
        self.prog = programs.compute("brt.comp", defines(**scene_defs, **bvh.defines(), BRT_MODE=MODES[mode],
                                                         WG_X=wg[0], WG_Y=wg[1]))
        self.image = self.fbo = None
        if mode == "panel":
            self.image = ctx.texture(size, 4, dtype="f1")
            self.fbo = ctx.framebuffer(color_attachments=[self.image])
        elif mode == "views":
            self.image = ctx.texture_array((size[0], size[1], layers), 4, dtype="f1")

    def _common(self, scene, cams) -> None:
        self.bvh.bind(self.prog)
        set_camera(self.prog, cams)
        set_lights(self.prog, scene)
        set_uniform(self.prog, "background", tuple(float(c) for c in scene.background))

    def trace_panel(self, panel_map, scene, cams) -> None:
        """Trace every panel subpixel into the panel texture."""
        self._common(scene, cams)
        panel_map.bind(self.prog, cams.rig.views)
        self.image.bind_to_image(BRT_IMAGE, read=False, write=True)
        w, h = panel_map.display.size
        rows = max(self.wg[1], (CHUNK // w) // self.wg[1] * self.wg[1])
        for y in range(0, h, rows):
            set_uniform(self.prog, "origin", (0, y, 0))
            self.prog.run(math.ceil(w / self.wg[0]), math.ceil(min(rows, h - y) / self.wg[1]), 1)
        self.ctx.memory_barrier(moderngl.FRAMEBUFFER_BARRIER_BIT | moderngl.TEXTURE_UPDATE_BARRIER_BIT)

    def copy_panel(self, framebuffer) -> None:
        """Blit the traced panel into ``framebuffer`` (the panel's size)."""
        self.ctx.copy_framebuffer(framebuffer, self.fbo)

    def trace_views(self, scene, cams) -> None:
        """Trace every pixel of every view into the view array."""
        self._common(scene, cams)
        self.image.bind_to_image(BRT_IMAGE, read=False, write=True)
        w, h = cams.rig.view_size
        n = cams.rig.views
        per = max(1, CHUNK // (w * h))
        for v in range(0, n, per):
            set_uniform(self.prog, "origin", (0, 0, v))
            self.prog.run(math.ceil(w / self.wg[0]), math.ceil(h / self.wg[1]), min(per, n - v))
        self.ctx.memory_barrier(moderngl.TEXTURE_UPDATE_BARRIER_BIT)

    def read_views(self) -> np.ndarray:
        """(N, H, W, 3) uint8, rows top-down."""
        w, h, n = self.image.size
        data = np.frombuffer(self.image.read(), dtype=np.uint8).reshape(n, h, w, 4)
        return np.ascontiguousarray(data[:, ::-1, :, :3])

    def trace_rays(self, origins, dirs, t_min: float, t_max: float) -> dict:
        """Nearest hits of world-space rays (K, 3) with t in [t_min, t_max): t (inf: miss),
        obj (scene object), tri (that object's mesh triangle), front (bool); -1 for a miss."""
        k = len(origins)
        rays = np.zeros((k, 2, 4), dtype=np.float32)
        rays[:, 0, :3], rays[:, 1, :3] = origins, dirs
        ray_buf = self.ctx.buffer(rays.tobytes())
        hit_buf = self.ctx.buffer(reserve=k * 16)
        try:
            self.bvh.bind(self.prog)
            ray_buf.bind_to_storage_buffer(BRT_RAY_BUFFER)
            hit_buf.bind_to_storage_buffer(BRT_HIT_BUFFER)
            set_uniform(self.prog, "near_plane", float(t_min))
            set_uniform(self.prog, "far_plane", float(t_max))
            set_uniform(self.prog, "ray_count", k)
            for start in range(0, k, CHUNK):
                set_uniform(self.prog, "origin", (start, 0, 0))
                self.prog.run(math.ceil(min(CHUNK, k - start) / self.wg[0]), 1, 1)
            self.ctx.memory_barrier(moderngl.BUFFER_UPDATE_BARRIER_BIT)
            raw = np.frombuffer(hit_buf.read(), dtype=np.int32).reshape(k, 4)
        finally:
            ray_buf.release()
            hit_buf.release()
        t = raw[:, 0].view(np.float32).astype(np.float64)
        slot = raw[:, 2].astype(np.int64)
        hit = slot >= 0
        return {"t": np.where(hit, t, np.inf), "obj": np.where(hit, self.bvh.slot_object[slot], -1),
                "tri": np.where(hit, self.bvh.slot_triangle[slot], -1), "front": raw[:, 3] != 0}

    def release(self):
        if self.prog is None:
            return
        if self.fbo is not None:
            release_framebuffer(self.ctx, self.fbo, self.image)
        elif self.image is not None:
            self.image.release()
        self.fbo = self.image = None
        self.programs.put(self.prog)
        self.prog = None
