#!/usr/bin/env python3
"""Write the player's key table (hrtgl/player/controls.py KEY_TABLE) into docs/player.md, between its
<!-- keys:begin ... --> and <!-- keys:end --> lines (tests/test_player.py checks it is current).

    .venv/bin/python tools/doc_keys.py [docs/player.md]
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl.output import atomic_write_bytes  # noqa: E402
from hrtgl.player import KEYS_BEGIN, KEYS_END, key_table_markdown  # noqa: E402


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else ROOT / "docs" / "player.md"
    text = path.read_text()
    if KEYS_BEGIN not in text or KEYS_END not in text:
        print(f"doc_keys: error: {path}: no {KEYS_BEGIN} ... {KEYS_END} block", file=sys.stderr)
        return 2
    head, rest = text.split(KEYS_BEGIN, 1)
    tail = rest.split(KEYS_END, 1)[1]
    atomic_write_bytes(path, (head + key_table_markdown() + tail).encode())
    print(f"wrote the key table into {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
