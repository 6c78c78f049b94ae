"""Scene geometry on the GPU and the layered draw shared by stage 1 and ECVIR.

One instanced draw per object covers many views: instance i goes to layer i
(``gl_Layer`` from the vertex shader, GL_ARB_shader_viewport_layer_array),
transformed by record ``layer_base + i`` of the bound view buffer.
"""
from __future__ import annotations

import moderngl
import numpy as np

from ..meshes import MeshData, build_mesh
from ..scene import Scene
from .common import set_matrix, set_uniform


class SceneGeometry:
    """Vertex/index buffers of every scene object; VAOs made per program on demand."""

    def __init__(self, ctx, scene: Scene, meshes: list[MeshData] | None = None):
        self.ctx = ctx
        self.scene = scene
        self.meshes = meshes if meshes is not None else [build_mesh(o) for o in scene.objects]
        self._buffers = []
        for mesh in self.meshes:
            interleaved = np.hstack([mesh.positions, mesh.normals]).astype(np.float32)
            vbo = ctx.buffer(interleaved.tobytes())
            ibo = ctx.buffer(mesh.indices.astype(np.uint32).tobytes())
            self._buffers.append((vbo, ibo))
        self._vaos: dict[int, tuple] = {}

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

    def _vaos_for(self, prog):
        key = id(prog)   # the entry holds prog, so the id stays its own
        if key not in self._vaos:
            self._drop_released()
            self._vaos[key] = (prog, [
                self.ctx.vertex_array(prog, [(vbo, "3f 3f", "in_position", "in_normal")], index_buffer=ibo,
                                      index_element_size=4)
                for vbo, ibo in self._buffers])
        return self._vaos[key][1]

    def _drop_released(self):
        """Release the VAOs of programs released since they were made (a pass rebuilt for new
        rig values gets a new program; without this its old VAOs would leak)."""
        for key, (prog, vaos) in list(self._vaos.items()):
            if isinstance(prog.mglo, moderngl.InvalidObject):
                for vao in vaos:
                    vao.release()
                del self._vaos[key]

    def draw(self, prog, frame: int, layer_base: int, instances: int) -> None:
        """Draw every object once per layer with its transform and material uniforms."""
        set_uniform(prog, "layer_base", int(layer_base))
        for obj, vao in zip(self.scene.objects, self._vaos_for(prog)):
            m = self.scene.object_matrix(obj, frame)
            set_matrix(prog, "model", m)
            normal = np.linalg.inv(m[:3, :3]).T
            set_matrix(prog, "normal_matrix", normal)
            mat = obj.material
            set_uniform(prog, "kd", mat.diffuse)
            set_uniform(prog, "ks", mat.specular)
            set_uniform(prog, "shininess", float(mat.shininess))
            vao.render(instances=instances)

    def release(self):
        for _, vaos in self._vaos.values():
            for vao in vaos:
                vao.release()
        self._vaos.clear()
        for vbo, ibo in self._buffers:
            vbo.release()
            ibo.release()
        self._buffers = []
