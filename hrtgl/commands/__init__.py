"""CLI commands, one module each with ``add_parser(subparsers)`` and ``run(args)``."""
from . import compare, play, render

COMMANDS = [render, compare, play]
