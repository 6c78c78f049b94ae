"""CLI commands, one module each with ``add_parser(subparsers)`` and ``run(args)``."""
from . import compare, interleave, play, render

COMMANDS = [render, compare, play, interleave]
