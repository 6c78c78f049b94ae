"""hrtgl: real-time super-multiview rendering with the hybrid rendering technique (HRT).

Public API: :class:`Renderer`, :func:`load_scene`, :func:`load_display`,
:func:`resolve_rig`, :func:`create_context`.
"""
from .cameras import CameraArray
from .context import create_context
from .display import Display, load_display
from .errors import HrtglError
from .renderer import Renderer
from .rig import Rig, resolve_rig
from .scene import Scene, load_scene

__all__ = ["Renderer", "load_scene", "load_display", "resolve_rig", "create_context", "CameraArray",
           "Rig", "Display", "Scene", "HrtglError"]
__version__ = "0.1.0"
