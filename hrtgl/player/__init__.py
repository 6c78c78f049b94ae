"""The player: the panel image in a fullscreen GLFW window on the SMV display, the rig, the
camera and the method changed live from the keyboard.

    source = SceneSource(scene, display, method="hrt")   # or QuiltSource(quilt_sequence(path), display)
    with Player(source, monitor=None) as p:              # opens the window, then the source on its context
        p.run()                                          # until Q / Esc / --frames

One module per part: ``window`` (GLFW, the monitor, the context from
:func:`hrtgl.context.create_context`), ``controls`` (the key table as data and what each
key does, without GLFW), ``overlay`` (the on-screen text), ``source`` (the frame sources:
a scene through the same :class:`~hrtgl.renderer.Renderer` as headless, rendering into the
window's framebuffer, or quilts), ``loop`` (:class:`Player`: :meth:`~Player.tick` draws
one frame, :meth:`~Player.run` loops).
"""
from .controls import (ANGLE_COARSE, ANGLE_FINE, D_H_COARSE, D_H_FINE, KEY_TABLE, KEYS_BEGIN, KEYS_END, MOVE_COARSE,
                       MOVE_FINE, Controls, key_table_markdown, key_table_text)
from .loop import Player
from .source import QuiltSource, SceneSource
from .window import choose_monitor

__all__ = ["Player", "SceneSource", "QuiltSource", "Controls", "choose_monitor", "key_table_text",
           "key_table_markdown", "KEY_TABLE", "KEYS_BEGIN", "KEYS_END", "ANGLE_COARSE", "ANGLE_FINE",
           "D_H_COARSE", "D_H_FINE", "MOVE_COARSE", "MOVE_FINE"]
