"""CLI commands, one module each with ``add_parser(subparsers)`` and ``run(args)``."""
from . import compare, render

COMMANDS = [render, compare]
