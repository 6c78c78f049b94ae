"""Video out and in: panels and quilts encoded with PyAV (FFmpeg), videos decoded to RGB frames.

Two encodings, both H.264 (ENCODINGS):

- ``panel``: libx264rgb, RGB 4:4:4, qp 0: lossless. An interleaved panel puts
  neighbouring subpixels of different views side by side; chroma subsampling
  averages them and destroys the image (measured: docs/video-chroma.md).
- ``quilt``: libx264, 4:2:0 (yuv420p, BT.709, limited range), crf 15: the
  common H.264 that Looking Glass players accept; views are ordinary images
  (chroma averaged over 2x2 pixels by area, upsampled bicubic on decoding).

    with VideoWriter("clip.mp4", "panel", fps=30) as video:   # a temporary file until the block ends
        video.write(panel)                                   # (H, W, 3) uint8, rows top-down
    with VideoReader("clip_qs4x4a1.3333.mp4") as video:
        video.size, video.fps, video.frames                  # (W, H), frames per second, frame count
        for image in video: ...                              # (H, W, 3) uint8, rows top-down

A video is written whole or not at all: into a temporary file beside the
target, renamed over it when the writer closes cleanly, deleted when the block
raises. PyAV is an optional dependency (``pip install 'hrtgl[video]'``);
require_av() says so in one line where it is missing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from .errors import HrtglError
from .output import commit_temp, discard_temp, temp_beside

# container format of each video file extension (FFmpeg's muxer names); all three carry H.264
VIDEO_SUFFIXES = {".mp4": "mp4", ".mov": "mov", ".mkv": "matroska"}
DEFAULT_FPS = 30.0
MAX_FPS = 1000.0
INSTALL_HINT = "pip install 'hrtgl[video]' (or: pip install av)"


def require_av():
    """The ``av`` module (PyAV), or HrtglError saying how to install it."""
    try:
        import av
    except ImportError:
        raise HrtglError(f"video needs PyAV, which is not installed: {INSTALL_HINT}") from None
    return av


def is_video(path) -> bool:
    return Path(path).suffix.lower() in VIDEO_SUFFIXES


def video_format(path) -> str:
    """FFmpeg's container name for ``path``'s extension; HrtglError naming the file otherwise."""
    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        known = ", ".join(VIDEO_SUFFIXES)
        raise HrtglError(f"{path}: unknown video extension {suffix or '(none)'!r}: use one of {known}")
    return VIDEO_SUFFIXES[suffix]


def check_fps(fps: float) -> Fraction:
    """The frame rate as the exact fraction the container stores (29.97 -> 2997/100)."""
    if not isinstance(fps, (int, float)) or not math.isfinite(fps) or not 0 < fps <= MAX_FPS:
        raise HrtglError(f"--fps {fps}: must be a number in (0, {MAX_FPS:g}] (frames per second)")
    rate = Fraction(fps).limit_denominator(1001)
    if rate <= 0:
        raise HrtglError(f"--fps {fps}: too small")
    return rate


def fps_arg(text: str) -> float:
    """argparse type of ``--fps``."""
    import argparse
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number (frames per second)") from None
    try:
        check_fps(value)
    except HrtglError:
        raise argparse.ArgumentTypeError(f"'{text}' must be in (0, {MAX_FPS:g}] frames per second") from None
    return value


@dataclass(frozen=True)
class Encoding:
    """One way of encoding RGB frames: codec, pixel format, codec options, colour tags."""
    name: str
    codec: str
    pix_fmt: str
    options: dict = field(default_factory=dict)
    description: str = ""
    yuv: bool = False          # converted RGB -> Y'CbCr (BT.709, limited range) before encoding

    @property
    def subsampled(self) -> bool:
        return self.pix_fmt.endswith("420p")

    def check_size(self, width: int, height: int, path) -> None:
        if self.subsampled and (width % 2 or height % 2):
            raise HrtglError(f"{path}: {width}x{height} frames: 4:2:0 video needs an even width and height "
                             "(change --view-size or --views)")

    def record(self) -> dict:
        return {"encoding": self.name, "codec": self.codec, "pix_fmt": self.pix_fmt, "options": dict(self.options),
                "description": self.description}


ENCODINGS = {
    # lossless, so the preset trades only size for time: veryfast took half medium's time on a
    # 7680x4320 frame (test-small panels tiled; 2 CPU cores) for a file 1.5 % larger
    "panel": Encoding("panel", "libx264rgb", "rgb24", {"qp": "0", "preset": "veryfast"},
                      "H.264 RGB 4:4:4, lossless (libx264rgb, qp 0)"),
    "quilt": Encoding("quilt", "libx264", "yuv420p", {"crf": "15", "preset": "medium"},
                      "H.264 4:2:0 (libx264, yuv420p BT.709, crf 15)", yuv=True),
}


def _ffmpeg_text(exc) -> str:
    text = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    return str(text).strip().splitlines()[0]


class VideoWriter:
    """Encodes (H, W, 3) uint8 RGB frames (rows top-down) into a video file, atomically.

    ``encoding`` is a key of ENCODINGS (or an Encoding); every frame must have the first frame's size.
    The target is replaced only by ``close()`` (or a with-block that ends without an
    exception); ``abort()`` (or an exception in the block) leaves no file behind."""

    def __init__(self, path, encoding: str | Encoding = "panel", fps: float = DEFAULT_FPS):
        av = require_av()
        self.path = Path(path)
        self.format = video_format(self.path)
        if not isinstance(encoding, Encoding) and encoding not in ENCODINGS:
            raise HrtglError(f"encoding {encoding!r}: must be one of {', '.join(ENCODINGS)}")
        self.encoding = encoding if isinstance(encoding, Encoding) else ENCODINGS[encoding]
        self.rate = check_fps(fps)
        self.frames = 0
        self.size: tuple[int, int] | None = None
        self._stream = None
        self._tmp = temp_beside(self.path)
        options = {"movflags": "+faststart"} if self.format in ("mp4", "mov") else {}
        try:
            self._container = av.open(str(self._tmp), "w", format=self.format, options=options)
        except av.error.FFmpegError as exc:
            discard_temp(self._tmp)
            raise HrtglError(f"{self.path}: cannot write the video: {_ffmpeg_text(exc)}") from None

    def _open_stream(self, width: int, height: int) -> None:
        enc = self.encoding
        enc.check_size(width, height, self.path)
        try:
            stream = self._container.add_stream(enc.codec, rate=self.rate)
        except Exception as exc:   # PyAV raises UnknownCodecError (a ValueError) or FFmpegError
            raise HrtglError(f"{self.path}: this PyAV's FFmpeg has no {enc.codec} encoder ({_ffmpeg_text(exc)}); "
                             "the PyPI wheels of av include it") from None
        stream.width, stream.height, stream.pix_fmt = width, height, enc.pix_fmt
        stream.options = dict(enc.options)
        if enc.yuv:   # tag what the conversion does, so players invert it the same way
            cc = stream.codec_context
            cc.colorspace, cc.color_primaries, cc.color_trc, cc.color_range = 1, 1, 1, 1   # BT.709, tv range
        self._stream = stream
        self.size = (width, height)

    def write(self, image: np.ndarray) -> None:
        """Append one frame: (H, W, 3) uint8 RGB, rows top-down."""
        import av
        from av.video.reformatter import ColorRange, Colorspace, Interpolation
        if self._container is None:
            raise HrtglError(f"{self.path}: the video is already closed")
        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
            raise HrtglError(f"{self.path}: frames must be (H, W, 3) uint8, got {image.shape} {image.dtype}")
        h, w = image.shape[:2]
        if self._stream is None:
            self._open_stream(w, h)
        elif (w, h) != self.size:
            raise HrtglError(f"{self.path}: frame {self.frames} is {w}x{h}, the video's frames are "
                             f"{self.size[0]}x{self.size[1]}")
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
        if self.encoding.yuv:
            frame = frame.reformat(format=self.encoding.pix_fmt, dst_colorspace=Colorspace.ITU709,
                                   dst_color_range=ColorRange.MPEG, interpolation=Interpolation.AREA)
        frame.pts = self.frames
        frame.time_base = 1 / self.rate
        try:
            self._container.mux(self._stream.encode(frame))
        except av.error.FFmpegError as exc:
            raise HrtglError(f"{self.path}: cannot encode frame {self.frames}: {_ffmpeg_text(exc)}") from None
        self.frames += 1

    def close(self) -> Path:
        """Flush the encoder, finish the file and rename it to the target; returns the path."""
        import av
        if self._container is None:
            return self.path
        if self.frames == 0:
            self.abort()
            raise HrtglError(f"{self.path}: no frames to write")
        try:
            self._container.mux(self._stream.encode(None))
            self._container.close()
        except av.error.FFmpegError as exc:
            self.abort()
            raise HrtglError(f"{self.path}: cannot finish the video: {_ffmpeg_text(exc)}") from None
        self._container = None
        commit_temp(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the video: the temporary file is deleted, the target left as it was."""
        if self._container is not None:
            try:
                self._container.close()
            except Exception:   # a half-set-up muxer may refuse to finish; the file goes anyway
                pass
            self._container = None
        discard_temp(self._tmp)

    def record(self) -> dict:
        """What render.json-style records say about this video."""
        fps = float(self.rate)
        return {"file": str(self.path), **self.encoding.record(), "fps": fps,
                "frames": self.frames, "size": list(self.size) if self.size else None}

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if kind is None:
            self.close()
        else:
            self.abort()


class VideoReader:
    """The frames of a video file as (H, W, 3) uint8 RGB arrays, rows top-down.

    ``size`` (width, height), ``fps`` (float, None when the file does not say) and ``frames``
    (the count, from the container or by counting packets) are known on opening; iterate to
    decode from the start, or ``frame(i)`` for sequential access that restarts when ``i`` goes back."""

    def __init__(self, path):
        self.av = require_av()
        self.path = Path(path)
        video_format(self.path)
        if not self.path.is_file():
            raise HrtglError(f"{self.path}: video file not found")
        container = self._open()
        try:
            stream = container.streams.video[0]
            self.size = (stream.codec_context.width, stream.codec_context.height)
            rate = stream.average_rate or stream.guessed_rate
            self.fps = float(rate) if rate else None
            self.codec = stream.codec_context.name
            self.frames = stream.frames or sum(1 for p in container.demux(stream) if p.size)
        except self.av.error.FFmpegError as exc:
            raise HrtglError(f"{self.path}: cannot read the video: {_ffmpeg_text(exc)}") from None
        finally:
            container.close()
        if self.frames < 1 or min(self.size) < 1:
            raise HrtglError(f"{self.path}: the video holds no frames")
        self._decoder = None
        self._next = 0
        self._last: tuple[int, np.ndarray] | None = None

    def _open(self):
        av = self.av
        try:
            container = av.open(str(self.path), "r")
        except PermissionError:
            raise HrtglError(f"{self.path}: video file is not readable (permission denied)") from None
        except (av.error.FFmpegError, OSError) as exc:
            raise HrtglError(f"{self.path}: cannot read the video: {_ffmpeg_text(exc)}") from None
        if not container.streams.video:
            container.close()
            raise HrtglError(f"{self.path}: cannot read the video: it holds no video stream")
        return container

    def _frames(self):
        from av.video.reformatter import Interpolation as I
        UPSAMPLE = I.BICUBIC | I.ACCURATE_RND | I.FULL_CHR_H_INT   # 4:2:0 chroma; +1 dB over bilinear
        container = self._open()
        try:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            index = 0
            decoded = container.decode(stream)
            while True:
                try:
                    frame = next(decoded)
                except StopIteration:
                    return
                except self.av.error.FFmpegError as exc:
                    raise HrtglError(f"{self.path}: frame {index} does not decode: {_ffmpeg_text(exc)}") from None
                # the file's own matrix and range (BT.709 tv range for hrtgl's quilts; RGB for panels)
                extra = {"src_color_range": frame.color_range} if frame.color_range else {}
                yield frame.to_ndarray(format="rgb24", interpolation=UPSAMPLE, **extra)
                index += 1
        finally:
            container.close()

    def __iter__(self):
        return self._frames()

    def frame(self, index: int) -> np.ndarray:
        """Frame ``index`` (0-based): decoding goes on from the last frame asked for, or
        starts over when ``index`` is before it."""
        if not 0 <= index < self.frames:
            raise HrtglError(f"{self.path}: no frame {index} (the video has {self.frames})")
        if self._last is not None and self._last[0] == index:
            return self._last[1]
        if self._decoder is None or index < self._next:
            self.close()
            self._decoder, self._next = self._frames(), 0
        image = None
        while self._next <= index:
            image = next(self._decoder, None)
            if image is None:
                self.close()
                raise HrtglError(f"{self.path}: frame {self._next} is missing (the file says it has "
                                 f"{self.frames} frames)")
            self._next += 1
        self._last = (index, image)
        return image

    def close(self) -> None:
        if self._decoder is not None:
            self._decoder.close()
            self._decoder = None
        self._last = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def encode_images(path, images, encoding: str | Encoding, fps: float, total: int | None = None,
                  progress: bool = True) -> dict:
    """Encode an iterable of (H, W, 3) uint8 frames into ``path`` (atomically), with a tqdm bar
    when ``progress``; returns the writer's record."""
    import sys
    from tqdm import tqdm
    with VideoWriter(path, encoding, fps) as video:
        for image in tqdm(images, total=total, desc="video", unit="frame", file=sys.stderr,
                          disable=not progress):
            video.write(image)
    return video.record()
