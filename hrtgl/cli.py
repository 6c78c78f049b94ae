"""Command line: ``hrtgl <command> ...``. Each command lives in hrtgl/commands/.

Errors in the input print one line (``hrtgl: error: ...``) and exit with status 2;
``--debug`` shows the traceback instead.
"""
from __future__ import annotations

import argparse
import sys

from .errors import HrtglError


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line naming the command and the problem."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from .commands import COMMANDS
    parser = OneLineParser(prog="hrtgl", description="Real-time super-multiview rendering (HRT).")
    parser.add_argument("--version", action="version", version=f"hrtgl {__import__('hrtgl').__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for module in COMMANDS:
        p = module.add_parser(sub)
        p.add_argument("--debug", action="store_true", help="show tracebacks")
        p.set_defaults(_run=module.run)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except HrtglError as exc:
        if args.debug:
            raise
        print(f"hrtgl: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hrtgl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
