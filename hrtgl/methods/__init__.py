"""Rendering methods, one module each. A method turns the renderer's shared state
(scene geometry, camera array, panel map, stage cache) into a panel or views.

To add one: subclass :class:`Method` in a new module, decorate it with
:func:`register`, and import the module at the bottom of this file.
"""
from __future__ import annotations

import numpy as np

REGISTRY: dict[str, type] = {}


def register(cls):
    REGISTRY[cls.name] = cls
    return cls


class Method:
    """One way of producing a frame. ``r`` is the owning Renderer."""
    name = ""

    def __init__(self, renderer):
        self.r = renderer

    def prepare(self, frame: int) -> None:
        """Everything before the final pass (records stage times in r.timer)."""
        raise NotImplementedError

    def render_panel(self, framebuffer) -> None:
        """The final pass: the interleaved panel into ``framebuffer``."""
        raise NotImplementedError

    def views(self) -> np.ndarray:
        """(N, H, W, 3) uint8 views of the prepared frame, rows top-down."""
        raise NotImplementedError


from . import ecvir, hrt  # noqa: E402,F401  (registration)
from . import dibr  # noqa: E402,F401
from . import brt  # noqa: E402,F401
