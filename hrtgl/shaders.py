"""GLSL sources: locating glsl/, a small preprocessor, and a program cache.

The preprocessor keeps ``#version`` on line 1, inserts ``#define``s after it,
resolves ``#include "file"`` inside glsl/ (each file at most once per program,
an error on cycles) and emits ``#line LINE FILE`` directives so that compiler
messages point at the true file and line. Comments are kept. No substring
replacement is ever done on the source text.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from .errors import HrtglError

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_VERSION = re.compile(r"^\s*#\s*version\b")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_SOURCE_NUMBER = re.compile(r"\b(\d+):(\d+)\b|\b(\d+)\((\d+)\)")


def shader_dir() -> Path:
    """Directory holding the GLSL sources (installed package data or the repo's glsl/)."""
    env = os.environ.get("HRTGL_GLSL_DIR")
    if env:
        return Path(env)
    packaged = Path(__file__).resolve().parent / "_glsl"   # a plain pip install: package data
    if (packaged / "common_shading.glsl").is_file():
        return packaged
    repo = Path(__file__).resolve().parent.parent / "glsl"
    if repo.is_dir():
        return repo
    raise HrtglError("cannot find the GLSL sources (glsl/); reinstall hrtgl")


def _format_define(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value))
    if isinstance(value, str):
        return value
    raise TypeError(f"unsupported define value {value!r}")


class Source:
    """One preprocessed shader: ``text`` for the compiler, ``files`` for messages."""

    def __init__(self, name: str, defines: dict | None = None, root: Path | None = None):
        self.root = Path(root) if root else shader_dir()
        self.files: list[str] = []
        defines = dict(defines or {})
        for key in defines:
            if not _NAME.match(key):
                raise HrtglError(f"invalid GLSL define name {key!r}")
        lines = self._read(name)
        if not lines or not _VERSION.match(lines[0]):
            raise HrtglError(f"{name}: #version must be on line 1")
        out = [lines[0]]
        out += [f"#define {k} {_format_define(v)}" for k, v in sorted(defines.items())]
        included: set[str] = set()
        out += self._expand(name, lines, 1, included, stack=[name])
        self.text = "\n".join(out) + "\n"

    def _read(self, name: str) -> list[str]:
        path = self.root / name
        if not path.is_file():
            raise HrtglError(f"GLSL file not found: {name} (in {self.root})")
        return path.read_text().splitlines()

    def _expand(self, name, lines, start, included, stack):
        index = len(self.files)
        self.files.append(name)
        out = [f"#line {start + 1} {index}"]
        for number, line in enumerate(lines[start:], start + 1):
            match = _INCLUDE.match(line)
            if not match:
                out.append(line)
                continue
            child = match.group(1)
            if child in stack:
                raise HrtglError("GLSL include cycle: " + " -> ".join(stack + [child]))
            if child not in included:
                included.add(child)
                out += self._expand(child, self._read(child), 0, included, stack + [child])
            out.append(f"#line {number + 1} {index}")
        return out

    def annotate(self, message: str) -> str:
        """Rewrite 'N:LINE' / 'N(LINE)' source references in a compiler log to file names."""
        def repl(m):
            num, line = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
            i = int(num)
            return f"{self.files[i]}:{line}" if i < len(self.files) else m.group(0)
        return _SOURCE_NUMBER.sub(repl, message)


class ProgramCache:
    """Compiled programs keyed by (shader files, defines); one cache per context.

    Reference-counted: every get()/compute() is matched by a put() from the stage
    that owns the program, so programs for rig values no longer in use (e.g. an old
    view count baked in as a define) are released, not hoarded.
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self._programs: dict = {}
        self._refs: dict = {}

    def _key(self, stages: dict, defines: dict):
        return (tuple(sorted(stages.items())), tuple(sorted(defines.items())))

    def get(self, defines: dict | None = None, **stages):
        """stages: vertex_shader=, fragment_shader=, geometry_shader= file names."""
        defines = dict(defines or {})
        key = self._key(stages, defines)
        if key not in self._programs:
            sources = {kind: Source(name, defines) for kind, name in stages.items()}
            try:
                prog = self.ctx.program(**{k: s.text for k, s in sources.items()})
            except Exception as exc:  # moderngl raises a generic Error with the log
                log = str(exc)
                for s in sources.values():
                    log = s.annotate(log)
                raise HrtglError(f"GLSL compile failed ({', '.join(stages.values())}): {log}") from None
            self._programs[key] = prog
        return self._acquire(key)

    def _acquire(self, key):
        self._refs[key] = self._refs.get(key, 0) + 1
        return self._programs[key]

    def put(self, prog) -> None:
        """Give back a program obtained from get()/compute(); released when unused."""
        for key, p in self._programs.items():
            if p is prog:
                self._refs[key] -= 1
                if self._refs[key] <= 0:
                    del self._programs[key], self._refs[key]
                    prog.release()
                return

    def compute(self, name: str, defines: dict | None = None):
        defines = dict(defines or {})
        key = self._key({"compute_shader": name}, defines)
        if key not in self._programs:
            source = Source(name, defines)
            try:
                prog = self.ctx.compute_shader(source.text)
            except Exception as exc:
                raise HrtglError(f"GLSL compile failed ({name}): {source.annotate(str(exc))}") from None
            self._programs[key] = prog
        return self._acquire(key)

    def release(self):
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
        self._refs.clear()

    def __len__(self):
        return len(self._programs)
