"""Mesh files checked before trimesh parses them, so that a damaged file ends in a line
that says what is wrong and where, not in the parser's own words ("cannot reshape array
of size 106070 into shape (3)", or a bare buffer name).

- OBJ: the first malformed vertex, normal, texture-coordinate or face line, by number
  (the file is scanned with regular expressions: C speed, no Python loop per line). A
  file that ends without a newline was most likely cut off mid-line (every writer ends
  its last line): a warning says so, and a last line that is incomplete (a vertex of
  two numbers, a face of one index) is left out; the rest renders. Cut off before
  any face, it is an error.
  A missing material library or diffuse texture is a warning naming the path looked at.
- glTF (.gltf) and GLB: the JSON (and where it ends early), the GLB's header length
  against the file's size, every buffer and image an URI names (missing: where it was
  looked for; shorter than its byteLength: both sizes).

``check_file`` runs in the forked, bounded child of meshes.parse_mesh_parts; it raises
MeshFileError with the one-line reason.
"""
from __future__ import annotations

import json
import re
import struct
from pathlib import Path
from urllib.parse import unquote


class MeshFileError(Exception):
    """What is wrong with a mesh file, in plain words (the caller prefixes the path)."""


_NUM = rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)"
_REF = rb"-?\d+(?:/-?\d*(?:/-?\d+)?)?"
_END = rb"[ \t]*(?:#[^\n]*)?\r?$"


def _numbers(lo: int, hi: str) -> bytes:
    return rb"[ \t]+(?:" + _NUM + rb")(?:[ \t]+(?:" + _NUM + rb")){" + str(lo - 1).encode() + b"," + hi.encode() + b"}"


# (keyword, what a valid line holds after it, what it needs, in words)
_OBJ_LINES = [
    (b"v", _numbers(3, ""), "a vertex ('v') needs 3 numbers"),
    (b"vn", _numbers(3, "2"), "a normal ('vn') needs 3 numbers"),
    (b"vt", _numbers(1, "2"), "a texture coordinate ('vt') needs 1 to 3 numbers"),
    (b"f", rb"[ \t]+" + _REF + rb"(?:[ \t]+" + _REF + rb"){2,}",
     "a face ('f') needs 3 or more vertex indices (i, i/t, i//n or i/t/n)"),
]
# the first line of that keyword that is not valid (re.M: ^ and $ at every line)
_OBJ_BAD = [(re.compile(rb"^" + re.escape(key) + rb"(?=[ \t\r\n]|$)(?!" + body + _END + rb")[^\n]*", re.M | re.I),
             key, need) for key, body, need in _OBJ_LINES]
_OBJ_VALID = [(re.compile(rb"^" + re.escape(key) + body + _END, re.I), key) for key, body, _ in _OBJ_LINES]
_MTLLIB = re.compile(rb"^mtllib[ \t]+([^\r\n#]+?)[ \t]*\r?$", re.M)
_NEWMTL = re.compile(rb"^newmtl[ \t]+([^\r\n]+?)[ \t]*\r?$", re.M)
_MAP_KD = re.compile(rb"^[ \t]*map_Kd[ \t]+([^\r\n]+?)[ \t]*\r?$", re.M | re.I)


def _quote(line: bytes, limit: int = 60) -> str:
    text = line.rstrip(b"\r").decode("utf-8", "replace")
    return repr(text if len(text) <= limit else text[:limit] + "...")


def check_obj(path: Path, data: bytes) -> tuple[bytes | None, dict | None, list]:
    """(the text to parse where a cut-off last line was left out, else None; the unterminated
    last line as {'line': number, 'text': quoted, 'left_out': bool} or None; warnings as
    (kind, line) pairs, kind 'material' for a missing library or texture). Raises
    MeshFileError for a malformed line."""
    cut, text = None, None
    start = data.rfind(b"\n") + 1
    last = data[start:]
    if last.strip():   # the writer's last newline is missing: cut off?
        word = last.split(None, 1)[0].lower()
        valid = [p for p, key in _OBJ_VALID if key == word]
        left_out = bool(valid) and not valid[0].match(last)   # incomplete: parsing it would fail or mislead
        cut = {"line": data.count(b"\n") + 1, "text": _quote(last), "left_out": left_out}
        if left_out:
            data = text = data[:start]
    for pattern, key, need in _OBJ_BAD:
        m = pattern.search(data)
        if m:
            line = data.count(b"\n", 0, m.start()) + 1
            raise MeshFileError(f"line {line:,}: {need}: {_quote(m.group(0))}")
    warnings = []
    for lib in _MTLLIB.findall(data):
        name = lib.decode("utf-8", "replace")
        where = path.parent / name
        if not where.is_file():
            warnings.append(("material", f"{path}: material library '{name}' is missing (looked for {where}); "
                                         "its materials and textures are left out"))
            continue
        try:
            library = where.read_bytes()
        except OSError as exc:
            warnings.append(("material", f"{path}: material library '{name}' cannot be read "
                                         f"({exc.strerror or exc}); its materials and textures are left out"))
            continue
        names = [n.decode("utf-8", "replace") for n in _NEWMTL.findall(library)]
        for at, m in ((m.start(), m) for m in _MAP_KD.finditer(library)):
            image = m.group(1).split()[-1].decode("utf-8", "replace")   # options come before the file
            material = names[len(_NEWMTL.findall(library, 0, at)) - 1] if names else "?"
            target = where.parent / image
            if not target.is_file():
                warnings.append(("material", f"{path}: texture '{image}' of material '{material}' ({name}) is "
                                             f"missing (looked for {target}); the material renders without it"))
    return text, cut, warnings


def _check_gltf_doc(path: Path, doc, bin_chunk: int | None) -> None:
    if not isinstance(doc, dict):
        raise MeshFileError("the glTF JSON is not an object")
    for kind in ("buffers", "images"):
        items = doc.get(kind, [])
        if not isinstance(items, list):
            raise MeshFileError(f"the glTF '{kind}' is not a list")
        for i, item in enumerate(items):
            uri = item.get("uri") if isinstance(item, dict) else None
            what = f"{kind[:-1]} {i}"
            if uri is None:
                if kind == "buffers":    # the GLB's own binary chunk
                    need = item.get("byteLength", 0) if isinstance(item, dict) else 0
                    have = bin_chunk if bin_chunk is not None else 0
                    if isinstance(need, int) and have < need:
                        raise MeshFileError(f"{what} (the file's binary chunk) has {have:,} bytes, the glTF says "
                                            f"{need:,} (truncated?)")
                continue
            if not isinstance(uri, str):
                raise MeshFileError(f"{what}: its uri is not a string")
            if uri.startswith("data:"):
                continue
            target = path.parent / unquote(uri)
            if not target.is_file():
                raise MeshFileError(f"{what} '{uri}' is missing: looked for {target}")
            need = item.get("byteLength") if kind == "buffers" else None
            if isinstance(need, int) and target.stat().st_size < need:
                raise MeshFileError(f"{what} '{uri}' ({target}) has {target.stat().st_size:,} bytes, the glTF says "
                                    f"{need:,} (truncated?)")


def _json(text: bytes, what: str):
    try:
        return json.loads(text)
    except UnicodeDecodeError:
        raise MeshFileError(f"{what} is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        if exc.pos >= len(text.rstrip()) - 1:
            raise MeshFileError(f"{what} ends early, at byte {len(text):,} ({exc.msg}): truncated?") from None
        raise MeshFileError(f"{what} is not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None


def check_gltf(path: Path, data: bytes) -> None:
    _check_gltf_doc(path, _json(data, "the glTF JSON"), None)


def check_glb(path: Path, data: bytes) -> None:
    if len(data) < 20 or data[:4] != b"glTF":
        raise MeshFileError(f"not a binary glTF: {len(data):,} bytes without the 'glTF' header"
                            if data[:4] != b"glTF" else f"the file ends at byte {len(data):,}, inside its header")
    _, length, chunk, kind = struct.unpack_from("<III4s", data, 4)
    if len(data) < length:
        raise MeshFileError(f"the file ends at byte {len(data):,}, its header gives {length:,} (truncated?)")
    if kind != b"JSON":
        raise MeshFileError("the first chunk is not the glTF JSON")
    if 20 + chunk > len(data):
        raise MeshFileError(f"the JSON chunk of {chunk:,} bytes runs past the end of the file at byte {len(data):,}")
    bin_chunk = None
    at = 20 + chunk
    if at + 8 <= length:
        size, what = struct.unpack_from("<I4s", data, at)
        if what == b"BIN\x00":
            bin_chunk = min(size, len(data) - at - 8)
    _check_gltf_doc(path, _json(data[20:20 + chunk], "the glTF JSON chunk"), bin_chunk)


def check_file(path) -> tuple[bytes | None, dict | None, list]:
    """Check a mesh file before parsing: (text to parse instead of the file, or None; an OBJ's
    unterminated last line or None; warnings as (kind, line)): see check_obj. Raises MeshFileError."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".obj", ".gltf", ".glb"):
        return None, None, []
    data = path.read_bytes()
    if suffix == ".obj":
        return check_obj(path, data)
    if suffix == ".gltf":
        check_gltf(path, data)
    else:
        check_glb(path, data)
    return None, None, []
