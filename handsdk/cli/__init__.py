"""The ``handsdk`` command.

Every module in this package that defines ``register(subparsers)`` adds one subcommand, so a new
command is a new file here and nothing else changes. Subcommand modules import their heavy
dependencies inside their handler, so ``handsdk --help`` stays fast. A handsdk error that a
handler does not handle itself (a missing controller file, a bad setting, an unreachable
device) ends the command with one line naming it and exit status 2; ``-v`` shows its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="handsdk", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = logging.WARNING - 10 * args.verbose
    logging.basicConfig(level=max(level, logging.DEBUG), format="%(levelname)s %(name)s: %(message)s")
    from handsdk.interfaces.errors import HandsdkError

    try:
        return int(args.handler(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except HandsdkError as err:  # a bad file, setting or device: one line, not a traceback
        if args.verbose:
            raise
        print(f"handsdk {args.command}: {err} (handsdk -v shows its traceback)", file=sys.stderr)
        return 2
