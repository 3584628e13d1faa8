"""What CI provides that a developer's machine may lack: a test that needs it skips on a developer's machine,
but fails in CI when CI said it provides it (``WMR_MJ_CI_PROVIDES``, a space-separated list set by ``.ci/run``
for what it installed), so a missing tool there is a named failure, not a silent skip."""

from __future__ import annotations

import os

import pytest


def provided_by_ci(what: str) -> bool:
    """``what`` (``chromium``, ``vulkan``, ``paper``) is one of the things CI says it provides."""
    return what in os.environ.get("WMR_MJ_CI_PROVIDES", "").split()


def skip_unless_ci_provides(what: str, reason: str) -> None:
    """Skip with ``reason`` here; fail with it where CI provides ``what``."""
    if provided_by_ci(what):
        pytest.fail(f"CI provides {what}, yet {reason}")
    pytest.skip(reason)
