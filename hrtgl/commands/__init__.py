"""CLI commands, one module each with ``add_parser(subparsers)`` and ``run(args)``."""
from . import batch, bench, compare, interleave, play, render

COMMANDS = [render, compare, play, interleave, batch, bench]
