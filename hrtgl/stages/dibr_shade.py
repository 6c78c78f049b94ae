"""DIBR's final stage: the shaded reference colours warped through the dense views,
fused with interleaving (the colour+depth baseline; see methods/dibr.py).

The mirror of shade.py: ``render_panel`` reads one dense sample per displayed
subpixel, ``render_views`` every pixel of every view (evaluation path). Both go
through glsl/common_dibr.glsl, which reads the dense views with HRT's own
``dense_lookup`` and mixes colours where HRT mixes G-buffer attributes.
"""
from __future__ import annotations

import numpy as np

from .common import UNIT_DENSE_KEYS, UNIT_DENSE_LINKS, UNIT_REF_COLOR, UNIT_REF_DEPTH, set_uniform
from .shade import DenseViewPasses
from .. import gl


class DibrShading(DenseViewPasses):
    """Inputs: ``references`` (the ForwardViews holding the M shaded reference views), ``dense``."""

    def __init__(self, ctx, programs, layout, refs: int, sizes: dict):
        """``sizes``: stages.shade.stage_sizes(cams)."""
        super().__init__(ctx, programs, dict(N_REFS=refs, **sizes, **layout.defines()),
                         "dibr_interleave.frag", "dibr_views.frag")

    def _prepare(self, prog, scene, cams, references, dense):
        gl.bind_texture_array(UNIT_REF_DEPTH, references.target.depth_glo)
        references.colors.use(UNIT_REF_COLOR)
        for name, unit in (("ref_depth", UNIT_REF_DEPTH), ("ref_color", UNIT_REF_COLOR),
                           ("dense_keys", UNIT_DENSE_KEYS), ("dense_links", UNIT_DENSE_LINKS)):
            set_uniform(prog, name, unit)
        self._prepare_common(prog, scene, cams, dense)
