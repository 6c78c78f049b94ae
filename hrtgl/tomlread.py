"""Validated reading of TOML tables: every error names the file, the key and what is allowed."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

from .errors import HrtglError
from .infile import check_file, read_file


def load_toml(path: Path, what: str) -> dict:
    path = Path(path)
    check_file(path, what)
    try:
        text = read_file(path, what).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise HrtglError(f"{path}: {what} file is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise HrtglError(f"{path}: TOML syntax error: {exc}") from None


class Table:
    """A TOML table being read: typed getters with ranges, and a check for unknown keys."""

    def __init__(self, data, file: Path, section: str = ""):
        self.file = file
        self.section = section
        if not isinstance(data, dict):
            raise HrtglError(f"{file}: {self._where()} must be a table, got {type(data).__name__}")
        self.data = data
        self.used: set[str] = set()

    def _where(self, key: str | None = None) -> str:
        sec = f"[{self.section}]" if self.section else "top level"
        return f"{sec} {key}" if key else sec

    def fail(self, key: str, message: str):
        value = self.data.get(key, None)
        shown = f" = {value!r}" if key in self.data else ""
        raise HrtglError(f"{self.file}: {self._where(key)}{shown}: {message}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default=None):
        self.used.add(key)
        return self.data.get(key, default)

    def table(self, key: str, required: bool = False) -> "Table | None":
        self.used.add(key)
        if key not in self.data:
            if required:
                self.fail(key, "required table is missing")
            return None
        section = f"{self.section}.{key}" if self.section else key
        if not isinstance(self.data[key], dict):
            self.fail(key, "must be a table")
        return Table(self.data[key], self.file, section)

    def tables(self, key: str) -> list["Table"]:
        self.used.add(key)
        value = self.data.get(key, [])
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            self.fail(key, "must be an array of tables ([[" + key + "]])")
        section = f"{self.section}.{key}" if self.section else key
        return [Table(v, self.file, f"{section}[{i}]") for i, v in enumerate(value)]

    def number(self, key, default=None, lo=None, hi=None, lo_open=False, hi_open=False, required=False):
        self.used.add(key)
        if key not in self.data:
            if required or default is None:
                if required:
                    self.fail(key, "required value is missing")
                return None
            return float(default)
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, got {type(value).__name__}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(key, "must be finite")
        self._check_range(key, value, lo, hi, lo_open, hi_open)
        return value

    def integer(self, key, default=None, lo=None, hi=None, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                self.fail(key, "required value is missing")
            return default
        value = self.data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be an integer, got {type(value).__name__}")
        self._check_range(key, value, lo, hi, False, False)
        return int(value)

    def _check_range(self, key, value, lo, hi, lo_open, hi_open):
        bad_lo = lo is not None and (value <= lo if lo_open else value < lo)
        bad_hi = hi is not None and (value >= hi if hi_open else value > hi)
        if bad_lo or bad_hi:
            left = "" if lo is None else (f"> {lo:g}" if lo_open else f">= {lo:g}")
            right = "" if hi is None else (f"< {hi:g}" if hi_open else f"<= {hi:g}")
            self.fail(key, "must be " + " and ".join(s for s in (left, right) if s))

    def boolean(self, key, default=False):
        self.used.add(key)
        if key not in self.data:
            return default
        value = self.data[key]
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {type(value).__name__}")
        return value

    def string(self, key, default=None, choices=None, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                self.fail(key, "required value is missing")
            return default
        value = self.data[key]
        if not isinstance(value, str):
            self.fail(key, f"must be a string, got {type(value).__name__}")
        if choices is not None and value not in choices:
            self.fail(key, "must be one of " + ", ".join(sorted(choices)))
        return value

    def vector(self, key, length=3, default=None, lo=None, hi=None, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                self.fail(key, "required value is missing")
            return None if default is None else tuple(float(v) for v in default)
        value = self.data[key]
        if (not isinstance(value, list) or len(value) != length
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            self.fail(key, f"must be an array of {length} numbers")
        out = tuple(float(v) for v in value)
        if not all(math.isfinite(v) for v in out):
            self.fail(key, "must be finite numbers")
        for v in out:
            if (lo is not None and v < lo) or (hi is not None and v > hi):
                self.fail(key, f"each component must be in [{lo:g}, {hi:g}]")
        return out

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            known = ", ".join(sorted(self.used)) or "none"
            raise HrtglError(f"{self.file}: {self._where()}: unknown key '{unknown[0]}' (allowed: {known})")
