"""Command line: ``hrtgl <command> ...``. Each command lives in hrtgl/commands/.

Errors in the input print one line (``hrtgl: error: ...``) and exit with status 2;
``--debug`` shows the traceback instead. A failed command removes the output folders it
created and left empty.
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
    from .output import forget_created_dirs, remove_created_empty_dirs
    parser = build_parser()
    args = parser.parse_args(argv)
    forget_created_dirs()
    rc = 1
    try:
        rc = int(args._run(args) or 0)
        return rc
    except HrtglError as exc:
        if args.debug:
            raise
        print(f"hrtgl: error: {exc}", file=sys.stderr)
        rc = 2
        return rc
    except KeyboardInterrupt:
        print("hrtgl: interrupted", file=sys.stderr)
        rc = 130
        return rc
    finally:   # a failed command removes the output folders it created and left empty
        if rc == 0:
            forget_created_dirs()
        else:
            remove_created_empty_dirs()


if __name__ == "__main__":
    sys.exit(main())
