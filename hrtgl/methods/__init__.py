"""Rendering methods, one module each. A method turns its FrameInputs (which the Renderer
builds: scene geometry, camera array, panel map, stage cache, the rig and the options) into
a panel or views.

To add one: subclass :class:`Method` (hrtgl/methods/base.py) in a new module, decorate it
with :func:`register`, and import the module at the bottom of this file.
"""
from .base import REGISTRY, Method, register  # noqa: F401  (the package's names)
# each registers its method; this order is REGISTRY's (the player's Tab, error messages)
from . import ecvir, hrt, dibr, brt  # noqa: F401
