"""Errors that the CLI reports as one line with exit code 2 (bad input, never a traceback)."""

from __future__ import annotations

__all__ = ["ConfigError"]


class ConfigError(ValueError):
    """Bad user input: a scenario key, a CLI argument, a file.

    The message is one line that names the offending key or argument and what is allowed.
    """
