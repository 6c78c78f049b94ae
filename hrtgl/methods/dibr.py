"""Colour+depth DIBR, the baseline class the seed compares HRT against (GMMDIBR, MVDRT):
the M reference views are fully shaded from their own eyes (ECVIR's forward pass,
M layers), then their depth goes through HRT's own dense stage (the same
reprojection and hole fill, the same stage object) and the panel interleaves the
warped colours. The one difference from HRT is where shading happens: before the
warp (DIBR, view-dependent highlights frozen at the reference eyes) or after it
(HRT, each view's own eye)."""
from __future__ import annotations

from .. import gl
from ..stages.dense import DenseViews
from ..stages.dibr_shade import DibrShading
from ..stages.shade import stage_sizes
from ..stages.forward import ForwardViews
from .base import Method, register
from .hrt import HRT


@register
class DIBR(Method):
    name = "dibr"
    uses_refs = True
    warps = True
    reads_dense_views = True

    def references(self) -> ForwardViews:
        """The M reference views, shaded (colour array + the depth array the warp reads)."""
        f = self.inputs
        rig = f.rig
        size = f.cams.ref_size   # references carry the guard band (cameras.guard_pixels)
        return f.stages.get("dibr_references", (rig.refs, size),
                            lambda: ForwardViews(f.ctx, f.programs, size, rig.refs, f.scene_defs))

    def reference_cores(self) -> tuple[ForwardViews, object]:
        """The M reference views without the guard band, drawn exactly as ECVIR draws those
        cameras (the same view records and frustum), and the buffer of their view records."""
        f = self.inputs
        rig = f.rig
        views = f.stages.get("dibr_reference_cores", (rig.refs, rig.view_size),
                             lambda: ForwardViews(f.ctx, f.programs, rig.view_size, rig.refs, f.scene_defs))
        records = f.stages.get("dibr_core_records", (rig.refs,), lambda: f.ctx.buffer(reserve=rig.refs * 80))
        return views, records

    def dense(self) -> DenseViews:
        # HRT's dense stage itself (same programs): identical warping, always with the row
        # fill (DIBR has no G-buffer to trace into) and without the free-space test (the
        # seed's colour-DIBR baseline)
        return HRT(self.inputs).dense("fill", free_space=False)

    def dense_stats(self) -> dict[str, int]:
        return self.dense().stats()

    def shading(self) -> DibrShading:
        f = self.inputs
        sizes = stage_sizes(f.cams)
        return f.stages.get("dibr_shading", (f.rig.refs, f.layout, tuple(sizes.values())),
                            lambda: DibrShading(f.ctx, f.programs, f.layout, f.rig.refs, sizes))

    def prepare(self, frame, panel_only=False):
        f = self.inputs
        refs = self.references()
        with f.timer.stage("ref_shade"):
            refs.render(f.geometry, f.scene, f.ref_buffer, frame)
            if f.cams.guard:
                # The guard band widens the reference's frustum, which moves every vertex by a
                # rounding error in window coordinates: silhouettes and interpolants came out a
                # pixel or an 8-bit level apart from ECVIR's view from the same camera (58.9 dB
                # at worst on the real models). The reference's own columns are drawn again
                # with ECVIR's frustum and copied over (colour and depth, so the warp stays
                # consistent): DIBR's reference views are ECVIR's, bit for bit.
                cores, records = self.reference_cores()
                records.write(f.cams.view_records(f.rig.ref_views).tobytes())
                cores.render(f.geometry, f.scene, records, frame)
                for src, dst in ((cores.colors.glo, refs.colors.glo), (cores.target.depth_glo, refs.target.depth_glo)):
                    gl.copy_array_region(src, dst, f.cams.guard, f.rig.view_size, f.rig.refs)
        self.dense().run(refs.target.depth_glo, f.cams, f.timer)

    def render_panel(self, framebuffer):
        self.render_dense_panel(framebuffer, self.shading(), "warp_interleave", "warp_colors",
                                self.references(), self.dense())

    def views(self):
        f = self.inputs
        with f.timer.stage("warp_views"):
            return self.shading().render_views(f.scene, f.cams, self.references(), self.dense())

    def reference_depths(self) -> dict:
        """The shaded references' depth of the last frame: depth_raw (M, H, W) reversed-Z
        window depth and z (M, H, W) view depth (inf where nothing was drawn), rows top-down."""
        from .. import gl
        from ..cameras import view_depth
        cam = self.inputs.scene.camera
        refs = self.references()
        raw = gl.read_depth_array(refs.target.depth_glo, refs.size, refs.views)[:, ::-1]
        return {"depth_raw": raw, "z": view_depth(raw, cam.near, cam.far)}
