#!/usr/bin/env python
"""Command line of the reproduction. `python cli.py --help` lists the commands; every command
has `--help`. Bad input gets a one-line error on stderr and exit code 2, and nothing is
written. The commands live in fb_core/commands; this file only parses and dispatches."""

from __future__ import annotations

import argparse
import importlib
import sys

from fb_core.commands import COMMAND_MODULES
from fb_core.errors import UsageError


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (exit code 2, as argparse's default)."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="cli.py", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except UsageError as exc:
        print(f"cli.py: error: {exc}", file=sys.stderr)
        return 2
    return int(code or 0)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (
        BrokenPipeError
    ):  # the reader left early (`status | head`): no traceback (the recipe of Python's signal docs)
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
