"""How numbers are printed as text, in the library's tables and verdicts and in the generated documents
(:mod:`docs.build.numbers` builds on these): a figure reads the same everywhere.

Every function takes a number (SI units unless its name says otherwise) and returns text; documents are
compared exactly by ``--check``, so each format rounds to digits that a rerun reproduces.
"""

from __future__ import annotations

import math

__all__ = ["sig", "tiny", "fixed3"]


def sig(x: float, n: int = 3) -> str:
    """``x`` to ``n`` significant digits, plain or scientific as ``format(x, '.ng')`` chooses."""
    return format(float(x), f".{n}g")


def tiny(x: float, floor: float) -> str:
    """``|x|`` to 3 digits, or ``"< 1eK"`` (the next power of ten) when it is below ``floor``: round-off
    level numbers differ between machines in their digits, not in their order of magnitude."""
    x = abs(float(x))
    if x < floor:
        k = max(math.ceil(math.log10(x)) if x > 0 else -16, -16)
        return f"< 1e{k}"
    return f"{x:.3g}"


def fixed3(x: float | None) -> str:
    """Three significant digits in fixed notation where readable (``1e-3 <= |x| < 1e4``), else scientific
    with two decimals; ``"-"`` for a missing or non-finite number."""
    if x is None or not math.isfinite(x):
        return "-"
    a = abs(x)
    if a == 0:
        return "0"
    if a >= 1e4 or a < 1e-3:
        return f"{x:.2e}"
    digits = max(0, 2 - int(math.floor(math.log10(a))))
    return f"{x:.{digits}f}"
