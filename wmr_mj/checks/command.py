"""Argument handling shared by the study commands (``wmr-mj control-rate``, ``wmr-mj contact-study``).

Each study module defines ``add_arguments(parser)`` and ``cmd_...(args)``; :mod:`wmr_mj.cli` registers
them as subcommands, and :func:`standalone_main` runs the same parser and command for
``python -m wmr_mj.checks.<study>`` with the CLI's error handling (one line ``wmr-mj: error: ...``,
exit code 2, no traceback). This module cannot import :mod:`wmr_mj.cli` (it lies above the checks).
"""

from __future__ import annotations

import argparse
import math
import sys

from wmr_mj.errors import ConfigError

__all__ = ["OneLineParser", "standalone_main", "number_list", "positive_number", "EXIT_BAD_INPUT"]

EXIT_BAD_INPUT = 2


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line ``wmr-mj: error: ...`` and exit code 2."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"wmr-mj: error: {message}\n")


def positive_number(text: str) -> float:
    """argparse ``type``: a finite number > 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return x


def number_list(name: str, text: str, lo: float, hi: float) -> list[float]:
    """A comma-separated list of numbers in ``(lo, hi]``, or ``ConfigError`` naming ``name``."""
    parts = [p.strip() for p in str(text).split(",") if p.strip()]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and lo < v <= hi for v in vals):
        raise ConfigError(f"{name}: a comma-separated list of numbers in ({lo:g}, {hi:g}], got {text!r}")
    return vals


def standalone_main(prog: str, description: str, add_arguments, command, argv=None) -> int:
    """``python -m`` entry of a study: the subcommand's parser and command with the CLI's error handling."""
    ap = OneLineParser(prog=prog, description=description)
    add_arguments(ap)
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return int(command(args) or 0)
    except ConfigError as e:
        print(f"wmr-mj: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("wmr-mj: interrupted", file=sys.stderr)
        return 130
