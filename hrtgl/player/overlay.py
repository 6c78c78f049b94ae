"""The player's on-screen overlay: text (the status and the key table) rasterized with
Pillow's default font into a small texture, blended into the window's top-left corner."""
from __future__ import annotations

import math

from .controls import KEY_TABLE


def overlay_text(status: str, detail: str, frame: int, paused: bool) -> str:
    """What the overlay shows: the source's status line and detail, the frame, the keys."""
    state = "paused" if paused else "playing"
    return (f"hrtgl player  (H hides this)\n{status}\n{detail}  frame {frame} ({state})\n\n"
            + "\n".join(f"{k}\t{what}" for k, what in KEY_TABLE))


class Overlay:
    """Text rasterized with Pillow's default font into a small texture, blended in a corner."""

    MARGIN = 8

    def __init__(self, ctx, programs):
        self.ctx = ctx
        self.programs = programs
        self.prog = programs.get(vertex_shader="overlay.vert", fragment_shader="overlay.frag")
        self.vao = ctx.vertex_array(self.prog, [])
        self.texture = None
        self.text = None

    def _upload(self, text: str) -> None:
        """Lines of text; a tab splits a line into two columns (Pillow's default font is proportional)."""
        from PIL import Image, ImageDraw, ImageFont
        font = ImageFont.load_default()
        rows = [line.split("\t", 1) for line in text.split("\n")]
        ascent, descent = font.getmetrics()
        line_h, pad, gap = ascent + descent + 2, 4, 10
        col = max((font.getlength(r[0]) for r in rows if len(r) == 2), default=0) + gap
        width = max(font.getlength(r[0]) if len(r) == 1 else col + font.getlength(r[1]) for r in rows)
        size = (int(math.ceil(width)) + 2 * pad, line_h * len(rows) + 2 * pad)
        image = Image.new("RGBA", size, (0, 0, 0, 190))
        draw = ImageDraw.Draw(image)
        for n, parts in enumerate(rows):
            y = pad + n * line_h
            draw.text((pad, y), parts[0], font=font, fill=(255, 255, 255, 255))
            if len(parts) == 2:
                draw.text((pad + col, y), parts[1], font=font, fill=(255, 255, 255, 255))
        if self.texture is not None and self.texture.size != size:
            self.texture.release()
            self.texture = None
        if self.texture is None:
            self.texture = self.ctx.texture(size, 4)
            self.texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
        self.texture.write(image.tobytes())
        self.text = text

    def draw(self, text: str, framebuffer_size) -> None:
        """Blend ``text`` into the top-left corner, magnified by a whole factor on big panels."""
        if text != self.text:
            self._upload(text)
        fw, fh = framebuffer_size
        scale = max(1, fh // 600)
        w, h = self.texture.size[0] * scale, self.texture.size[1] * scale
        m = self.MARGIN * scale
        self.ctx.screen.use()
        self.ctx.viewport = (m, fh - m - h, w, h)
        self.texture.use(0)
        self.prog["overlay_text"].value = 0
        self.ctx.enable(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.SRC_ALPHA, self.ctx.ONE_MINUS_SRC_ALPHA
        self.vao.render(self.ctx.TRIANGLE_STRIP, vertices=4)
        self.ctx.disable(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.ONE, self.ctx.ZERO

    def release(self) -> None:
        if self.vao is None:
            return
        self.vao.release()
        if self.texture is not None:
            self.texture.release()
        self.programs.put(self.prog)
        self.vao = self.texture = None
