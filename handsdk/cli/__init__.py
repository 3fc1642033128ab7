"""The ``handsdk`` command.

Every module in this package that defines ``register(subparsers)`` adds one subcommand, so a new
command is a new file here and nothing else changes; ``SDK_COMMANDS`` lists those that work with
devices, backends and recordings, and ``--help`` shows the others (demonstrations, training,
studies) apart. Subcommand modules import their heavy dependencies inside their handler, so
``handsdk --help`` stays fast, and only parse and print: the work is in library functions. A bad
option value, or a handsdk error that a handler does not handle itself (a missing controller
file, a bad setting, an unreachable device), ends the command with one line naming it and exit
status 2; ``-v`` shows the error's traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from collections.abc import Sequence
from typing import NoReturn

SDK_COMMANDS = ("devices", "check", "emulate", "record", "replay", "view", "dataset", "demo", "eval")
GROUPS = (("SDK commands (devices, backends, recordings)", True),
          ("research commands (demonstrations, training, studies)", False))


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (the usage is one ``-h`` away)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} ({self.prog} -h shows the usage)\n")


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("handsdk")
    except PackageNotFoundError:  # a source checkout that was never pip-installed
        from handsdk import __version__

        return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="handsdk", usage="%(prog)s [-h] [-v] [--version] COMMAND ...",
                           description="The SDK of tactile, dexterous robot hands: devices, simulation,"
                                       " recordings, skills.",
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("--version", action="version", version=f"handsdk {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", help=argparse.SUPPRESS,
                                prog="handsdk")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    parser.epilog = _grouped_commands({a.dest: a.help or "" for a in sub._choices_actions})
    return parser


def _grouped_commands(helps: dict[str, str]) -> str:
    """The commands and their one-line help, the SDK's first (in ``SDK_COMMANDS`` order)."""
    width = max(map(len, helps)) + 2
    blocks = []
    for title, sdk in GROUPS:
        names = [n for n in SDK_COMMANDS if n in helps] if sdk else sorted(set(helps) - set(SDK_COMMANDS))
        blocks.append(f"{title}:\n" + "\n".join(f"  {n:<{width}}{helps[n]}" for n in names))
    return "\n\n".join(blocks) + "\n\nhandsdk COMMAND -h shows a command's options."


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
