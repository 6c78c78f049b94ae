"""Scene geometry on the GPU and the layered draw shared by stage 1 and ECVIR.

One instanced draw per object covers many views: instance i goes to layer i
(``gl_Layer`` from the vertex shader, GL_ARB_shader_viewport_layer_array),
transformed by record ``layer_base + i`` of the bound view buffer.

A mesh file with several materials is one object of several *parts*
(hrtgl/materials.py): ranges of its index buffer drawn one after another with
their own material uniforms; textured parts are drawn by the caller's
HAS_DIFFUSE_TEXTURE variant of the program (with a UV buffer), when it gives one.
Objects of one part and no texture take exactly the single-draw path.
"""
from __future__ import annotations

import heapq

import moderngl
import numpy as np

from ..meshes import MeshData, build_mesh
from ..scene import Scene
from .. import gl
from .common import COVER_BOXES, COVER_MARGIN, UNIT_DIFFUSE_MAP, UNIT_MATERIALS, set_matrix, set_uniform, whole_cover


COVER_TREE_DEPTH = 7   # levels of each mesh's cover tree below its root (at most 128 leaves)


def cover_tree(mesh: MeshData, depth: int = COVER_TREE_DEPTH) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A binary tree of boxes over ``mesh``'s triangles (its own space): each node's
    triangles split in halves at the median of their centroids along the widest axis,
    ``depth`` times (a node of one triangle is a leaf). (lo (n, 3), hi (n, 3), children
    (n, 2), -1 at a leaf), float64 boxes padded for rounding; node 0 is the root, each
    level's nodes after the level above."""
    pos = mesh.positions.astype(np.float64)
    idx = mesh.indices.astype(np.int64).reshape(-1, 3)
    v0, v1, v2 = pos[idx[:, 0]], pos[idx[:, 1]], pos[idx[:, 2]]
    t_lo, t_hi = np.minimum(np.minimum(v0, v1), v2), np.maximum(np.maximum(v0, v1), v2)
    centre = (v0 + v1 + v2) / 3.0
    pad = 1e-5 * max(1.0, float(np.abs(pos).max()))
    perm = np.arange(len(idx))       # the triangles, each node of a level holding a run of it
    runs = np.array([[0, len(idx)]])  # this level's nodes: perm[a:b]
    lo, hi, children = [], [], []
    first_id = 0                     # the id of this level's first node
    for d in range(depth + 1):
        # reduceat over the runs' starts and ends (a sentinel row past the end): the even
        # entries reduce each run
        cuts = runs.ravel()
        lo.append(np.minimum.reduceat(np.r_[t_lo[perm], t_lo[:1]], cuts)[::2] - pad)
        hi.append(np.maximum.reduceat(np.r_[t_hi[perm], t_hi[:1]], cuts)[::2] + pad)
        kids = np.full((len(runs), 2), -1, np.int64)
        nxt = []
        if d < depth:
            for k, (a, b) in enumerate(runs):
                if b - a < 2:
                    continue      # one triangle: a leaf
                run = perm[a:b]
                c = centre[run]
                axis = int(np.argmax(c.max(0) - c.min(0)))
                mid = a + (b - a) // 2
                perm[a:b] = run[np.argpartition(c[:, axis], (b - a) // 2)]
                kids[k] = first_id + len(runs) + len(nxt), first_id + len(runs) + len(nxt) + 1
                nxt += [(a, mid), (mid, b)]
        children.append(kids)
        first_id += len(runs)
        if not nxt:
            break
        runs = np.array(nxt)
    return np.concatenate(lo), np.concatenate(hi), np.concatenate(children)


def box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(n, 8, 3) corners of boxes lo, hi (n, 3)."""
    sel = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)], bool)
    return np.where(sel[None], hi[:, None], lo[:, None])


def place(points: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Points (..., 3) through the 4x4 model matrix ``m``."""
    return points @ m[:3, :3].T + m[:3, 3]


def project_rects(cams, views, corners: np.ndarray) -> np.ndarray:
    """(len(views), n, 4) int32 inclusive pixel rectangles x0, y0, x1, y1 (y up from the
    bottom row) holding every pixel whose centre's ray meets one of the boxes (n, 8, 3
    world corners) in each dense view of ``views``, COVER_MARGIN pixels wider, clipped to
    the view; a box with a corner nearer the cameras' plane than half the near distance
    (or behind it, where the projection flips) takes the whole view, one wholly beside
    the view an empty rectangle (x0 > x1 or y0 > y1)."""
    w, h = cams.rig.view_size
    n = len(corners)
    # the views share one orientation (cameras.view_matrix): one look-at, moved along the rig
    base = cams.view_matrix(0)
    mats = []
    for v in views:
        view = base.copy()
        view[:3, 3] -= base[:3, :3] @ ((cams.offsets[v] - cams.offsets[0]) * cams.right)
        mats.append(cams.projection(v) @ view)
    mats = np.stack(mats)                                                          # (V, 4, 4)
    clip = np.einsum("vij,pj->vpi", mats, np.c_[corners.reshape(-1, 3), np.ones(n * 8)]).reshape(len(views), n, 8, 4)
    behind = (clip[..., 3] <= cams.camera.near * 0.5).any(axis=2)                 # (V, n)
    wq = np.where(behind[..., None, None], 1.0, clip[..., 3:4])
    px = (clip[..., :2] / wq + 1.0) * 0.5 * np.array([w, h])
    lo = np.floor(px.min(axis=2) - 0.5) - COVER_MARGIN            # pixel centres lie at x + 0.5
    hi = np.ceil(px.max(axis=2) - 0.5) + COVER_MARGIN
    lo = np.where(behind[..., None], 0, np.maximum(lo, 0))
    hi = np.where(behind[..., None], [w - 1, h - 1], np.minimum(hi, [w - 1, h - 1]))
    return np.concatenate([lo, hi], axis=-1).astype(np.int32)


class SceneGeometry:
    """Vertex/index buffers of every scene object; VAOs made per program on demand."""

    def __init__(self, ctx, scene: Scene, meshes: list[MeshData] | None = None):
        self.ctx = ctx
        self.scene = scene
        self.meshes = meshes if meshes is not None else [build_mesh(o) for o in scene.objects]
        # each mesh's bounding box corners in its own space (8, 3), for the depth bounds
        self._corners = []
        for mesh in self.meshes:
            lo, hi = mesh.positions.min(0).astype(np.float64), mesh.positions.max(0).astype(np.float64)
            self._corners.append(box_corners(lo[None], hi[None])[0])
        self._cover = None   # cover_tree of each mesh, made by the first cover_boxes
        self._buffers = []
        for mesh in self.meshes:
            interleaved = np.hstack([mesh.positions, mesh.normals]).astype(np.float32)
            vbo = ctx.buffer(interleaved.tobytes())
            ibo = ctx.buffer(mesh.indices.astype(np.uint32).tobytes())
            self._buffers.append((vbo, ibo))
        self._vaos: dict[int, tuple] = {}
        # parts and textures of mesh files (none for primitives, or when the TOML gives a material)
        self._parts = [tuple(getattr(mesh, "parts", ())) if not obj.material_given else ()
                       for obj, mesh in zip(scene.objects, self.meshes)]
        self._uv_buffers, self._textures = [], []
        for parts, mesh in zip(self._parts, self.meshes):
            uvs = getattr(mesh, "uvs", None)
            used = uvs is not None and any(p.texture is not None for p in parts)
            self._uv_buffers.append(ctx.buffer(np.asarray(uvs, np.float32).tobytes()) if used else None)
            self._textures.append([_texture(ctx, img) for img in getattr(mesh, "textures", ())] if used else [])
        self.textured = any(b is not None for b in self._uv_buffers)
        # the scene's material table: each distinct (material, texture) once, in draw order
        # (the G-buffer stores an index into it; glsl/common_materials.glsl reads it). A
        # textured entry also holds its texture's mean colour and its index in
        # self.texture_keys (-1 where untextured), for traced hits (glsl/common_hit_surface.glsl).
        self._material_index: dict = {}
        self.texture_keys: list[tuple[int, int]] = []   # (object, texture of its mesh), record order
        means, slots = [], []
        for i, (obj, parts) in enumerate(zip(scene.objects, self._parts)):
            for key in [self._material_key(i, obj, p) for p in parts] or [(obj.material, None)]:
                if key not in self._material_index:
                    self._material_index[key] = len(self._material_index)
                    tex = key[1]
                    image = self.meshes[tex[0]].textures[tex[1]] if tex is not None else None
                    means.append(image[..., :3].reshape(-1, 3).mean(0) / 255.0 if image is not None else (1, 1, 1))
                    slots.append(len(self.texture_keys) if tex is not None else -1)
                    if tex is not None:
                        self.texture_keys.append(tex)
        self.material_records = np.array(
            [[*m.diffuse, 0.0, *m.specular, m.shininess, *mean, slot]
             for (m, _), mean, slot in zip(self._material_index, means, slots)], dtype=np.float32)
        self.material_buffer = ctx.buffer(self.material_records.tobytes())
        # read as RGBA32F texels, 3 per record (glsl/common_materials.glsl)
        self.material_texels = gl.BufferTexture(self.material_buffer, gl.GL_RGBA32F)

    def bind_materials(self) -> None:
        """The material table, for a pass that reads it (glsl/common_materials.glsl)."""
        self.material_texels.use(UNIT_MATERIALS)

    @property
    def triangles(self) -> int:
        return sum(m.triangles for m in self.meshes)

    def bounds(self, frame: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """World-space axis-aligned bounds of all objects at a frame."""
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for obj, mesh in zip(self.scene.objects, self.meshes):
            m = self.scene.object_matrix(obj, frame)
            pts = mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
            lo, hi = np.minimum(lo, pts.min(0)), np.maximum(hi, pts.max(0))
        return lo, hi

    def nearest_depth(self, cams) -> float:
        """A lower bound of any object's view depth over the whole animation (>= near).

        Animated objects are bounded by a sphere about the turntable centre holding
        their frame-0 bounding box, so the bound holds at every frame."""
        best = np.inf
        tt = self.scene.turntable
        for obj, corners in zip(self.scene.objects, self._corners):
            pts = place(corners, obj.model_matrix())
            if tt is not None and obj.animated:
                c = np.asarray(tt.center, dtype=np.float64)
                depth = (c - cams.position) @ cams.forward - np.linalg.norm(pts - c, axis=1).max()
            else:
                depth = ((pts - cams.position) @ cams.forward).min()
            best = min(best, depth)
        return float(max(best, cams.camera.near))

    def farthest_depth(self, cams, frame: int) -> float:
        """An upper bound of any object's view depth at a frame (the corners of each
        object's bounding box through its matrix; the views share one forward axis)."""
        best = 0.0
        for obj, corners in zip(self.scene.objects, self._corners):
            pts = place(corners, self.scene.object_matrix(obj, frame))
            best = max(best, float(((pts - cams.position) @ cams.forward).max()))
        return best

    def cover_boxes(self, cams, frame: int) -> np.ndarray:
        """(n, 8, 3) world corners of at most COVER_BOXES boxes that hold every triangle at
        this frame: a cut through the meshes' cover trees, from their roots, where the box
        whose rectangle in the middle view is largest is replaced by its two children, while
        there is room (a box that takes the whole view first). A scene of more objects than
        COVER_BOXES gets one box per object (its mesh's bounding box, placed)."""
        if len(self.meshes) > COVER_BOXES:
            return np.stack([place(c, self.scene.object_matrix(obj, frame)) for obj, c in zip(self.scene.objects, self._corners)])
        if self._cover is None:
            self._cover = [cover_tree(mesh) for mesh in self.meshes]
        trees = []
        for obj, (lo, hi, children) in zip(self.scene.objects, self._cover):
            trees.append((place(box_corners(lo, hi), self.scene.object_matrix(obj, frame)), children))
        middle = [cams.rig.views // 2]
        areas = []
        for corners, _ in trees:
            r = project_rects(cams, middle, corners)[0]
            areas.append(np.maximum(0, r[:, 2] - r[:, 0] + 1) * np.maximum(0, r[:, 3] - r[:, 1] + 1))
        cut = [(-float(areas[t][0]), t, 0) for t in range(len(trees))]
        heapq.heapify(cut)
        done = []
        while cut and len(cut) + len(done) < COVER_BOXES:
            neg, t, node = heapq.heappop(cut)
            kids = trees[t][1][node]
            if kids[0] < 0 or neg == 0.0:
                done.append((neg, t, node))   # a leaf, or a box outside the view
                continue
            for k in kids:
                heapq.heappush(cut, (-float(areas[t][k]), t, int(k)))
        return np.concatenate([trees[t][0][[node]] for _, t, node in cut + done])   # (boxes, 8, 3)

    def cover_rects(self, cams, frame: int, boxes: np.ndarray | None = None) -> np.ndarray:
        """(views, COVER_BOXES, 4) int32: per dense view, rectangles x0, y0, x1, y1 (pixels,
        inclusive; y up from the bottom row, as the dense arrays) outside which no pixel's
        ray meets a surface at this frame: those of cover_boxes (``boxes``, where the caller
        has them; project_rects; unused entries are empty). freespace.comp proves the
        background samples outside them free without a walk. A scene of more objects than
        COVER_BOXES gets each view whole."""
        if len(self.meshes) > COVER_BOXES:
            return whole_cover(cams.rig.views, cams.rig.view_size)   # more objects than boxes
        chosen = self.cover_boxes(cams, frame) if boxes is None else boxes
        out = np.tile(np.array([1, 1, 0, 0], np.int32), (cams.rig.views, COVER_BOXES, 1))
        out[:, :len(chosen)] = project_rects(cams, range(cams.rig.views), chosen)
        return out

    def _vaos_for(self, prog, uv: bool = False):
        key = id(prog)   # the entry holds prog, so the id stays its own
        if key not in self._vaos:
            self._drop_released()
            self._vaos[key] = (prog, [
                self.ctx.vertex_array(prog, [(vbo, "3f 3f", "in_position", "in_normal")]
                                      + ([(uvb, "2f", "in_uv")] if uv and uvb is not None else []),
                                      index_buffer=ibo, index_element_size=4)
                if not uv or uvb is not None else None
                for (vbo, ibo), uvb in zip(self._buffers, self._uv_buffers)])
        return self._vaos[key][1]

    def _drop_released(self):
        """Release the VAOs of programs released since they were made (a pass rebuilt for new
        rig values gets a new program; without this its old VAOs would leak)."""
        for key, (prog, vaos) in list(self._vaos.items()):
            if isinstance(prog.mglo, moderngl.InvalidObject):
                for vao in vaos:
                    if vao is not None:
                        vao.release()
                del self._vaos[key]

    def draw(self, prog, frame: int, layer_base: int, instances: int, textured_prog=None) -> None:
        """Draw every object once per layer with its transform and material uniforms.
        ``textured_prog``: the HAS_DIFFUSE_TEXTURE variant of ``prog`` for textured parts (without
        it they are drawn by ``prog`` with their material's factors only)."""
        set_uniform(prog, "layer_base", int(layer_base))
        tex_vaos = None
        if textured_prog is not None and self.textured:
            set_uniform(textured_prog, "layer_base", int(layer_base))
            set_uniform(textured_prog, "diffuse_map", UNIT_DIFFUSE_MAP)
            tex_vaos = self._vaos_for(textured_prog, uv=True)
        for i, (obj, vao) in enumerate(zip(self.scene.objects, self._vaos_for(prog))):
            m = self.scene.object_matrix(obj, frame)
            set_matrix(prog, "model", m)
            normal = np.linalg.inv(m[:3, :3]).T
            set_matrix(prog, "normal_matrix", normal)
            if self._parts[i]:
                self._draw_parts(i, obj, prog, vao, textured_prog, tex_vaos, m, normal, instances)
                continue
            self._set_material(prog, obj.material, self._material_index[(obj.material, None)])
            vao.render(instances=instances)

    def _draw_parts(self, i, obj, prog, vao, textured_prog, tex_vaos, m, normal, instances) -> None:
        for part in self._parts[i]:
            textured = part.texture is not None and tex_vaos is not None and tex_vaos[i] is not None
            p, v = (textured_prog, tex_vaos[i]) if textured else (prog, vao)
            if textured:
                set_matrix(p, "model", m)
                set_matrix(p, "normal_matrix", normal)
                self._textures[i][part.texture].use(UNIT_DIFFUSE_MAP)
            self._set_material(p, part.material or obj.material, self._material_index[self._material_key(i, obj, part)])
            v.render(instances=instances, first=3 * part.first, vertices=3 * part.count)

    def _material_key(self, i: int, obj, part) -> tuple:
        textured = part.texture is not None and self._uv_buffers[i] is not None
        return (part.material or obj.material, (i, part.texture) if textured else None)

    def triangle_materials(self, objects: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        """Material-table index of triangle ``triangles[k]`` of object ``objects[k]`` (int32),
        as the G-buffer pass would write it (a part's material, else the object's)."""
        objects = np.asarray(objects)
        triangles = np.asarray(triangles)
        out = np.empty(len(objects), dtype=np.int32)
        for i, obj in enumerate(self.scene.objects):
            sel = objects == i
            if not sel.any():
                continue
            parts = self._parts[i]
            first = self._material_key(i, obj, parts[0]) if parts else (obj.material, None)
            out[sel] = self._material_index[first]   # (the parts cover every triangle)
            for part in parts:
                in_part = sel & (triangles >= part.first) & (triangles < part.first + part.count)
                out[in_part] = self._material_index[self._material_key(i, obj, part)]
        return out

    def triangle_uvs(self, objects: np.ndarray, triangles: np.ndarray) -> np.ndarray:
        """(K, 3, 2) float32: the texture coordinates of the three vertices of triangle
        ``triangles[k]`` of object ``objects[k]``, as the textured G-buffer pass reads them
        (0 for objects drawn without a texture)."""
        objects = np.asarray(objects)
        triangles = np.asarray(triangles)
        out = np.zeros((len(objects), 3, 2), dtype=np.float32)
        for i, (mesh, uvb) in enumerate(zip(self.meshes, self._uv_buffers)):
            sel = objects == i
            if uvb is not None and sel.any():
                out[sel] = np.asarray(mesh.uvs, np.float32)[mesh.indices[triangles[sel]]]
        return out

    def texture(self, k: int):
        """The moderngl texture of ``self.texture_keys[k]``."""
        obj, tex = self.texture_keys[k]
        return self._textures[obj][tex]

    def _set_material(self, prog, mat, index: int) -> None:
        """A material as uniforms (ECVIR's forward pass) and as its table index (G-buffers)."""
        set_uniform(prog, "kd", mat.diffuse)
        set_uniform(prog, "ks", mat.specular)
        set_uniform(prog, "shininess", float(mat.shininess))
        set_uniform(prog, "material_index", index)

    def release(self):
        if getattr(self, "material_texels", None) is not None:
            self.material_texels.release()
            self.material_texels = None
        if getattr(self, "material_buffer", None) is not None:
            self.material_buffer.release()
            self.material_buffer = None
        for _, vaos in self._vaos.values():
            for vao in vaos:
                if vao is not None:
                    vao.release()
        self._vaos.clear()
        for uvb, textures in zip(getattr(self, "_uv_buffers", []), getattr(self, "_textures", [])):
            if uvb is not None:
                uvb.release()
            for tex in textures:
                tex.release()
        self._uv_buffers, self._textures = [], []
        for vbo, ibo in self._buffers:
            vbo.release()
            ibo.release()
        self._buffers = []


def _texture(ctx, image: np.ndarray):
    """An (H, W, 4) uint8 image (rows top-down) as a mipmapped, repeating RGBA8 texture
    (GL's t = 0 is the bottom row, as mesh files' UVs expect)."""
    h, w = image.shape[:2]
    tex = ctx.texture((w, h), 4, np.ascontiguousarray(image[::-1]).tobytes())
    tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    return tex
