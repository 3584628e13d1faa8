"""How the generated documents print numbers: the one set of number formats every renderer of
:mod:`docs.build` uses, so that a figure is printed the same way in every document.

Every function takes a number (SI units unless its name says otherwise) and returns text; ``--check``
compares documents exactly, so each format rounds to digits that a rerun reproduces.
"""

from __future__ import annotations

import math

from wmr_mj.number_text import fixed3, sig, tiny

__all__ = ["sig", "tiny", "sci", "fixed3", "maybe", "interval", "ms", "hz", "words", "ratio_range"]






def sci(x: float, decimals: int = 3, floor: float = 1e-12) -> str:
    """Scientific with ``decimals`` decimals, or a bound (:func:`tiny`) below ``floor`` (round-off)."""
    return tiny(x, floor) if abs(x) < floor else f"{x:.{decimals}e}"




def maybe(x: float | None, unit: str = "", digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits followed by ``unit``, or ``"none"`` when it is missing or
    not finite."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "none"
    return f"{x:.{digits}g}{unit}"


def interval(lo_hi, digits: int = 3) -> str:
    """``[lo, hi]`` to ``digits`` significant digits."""
    lo, hi = lo_hi
    return f"[{lo:.{digits}g}, {hi:.{digits}g}]"


def ms(period_s: float) -> str:
    """A period given in seconds, printed in milliseconds: ``"1.5 ms"``."""
    return f"{period_s * 1e3:g} ms"


def hz(period_s: float) -> str:
    """The rate of a period given in seconds, to the hertz: ``"667 Hz"``."""
    return f"{1 / period_s:.0f} Hz"


def words(items) -> str:
    """``"a"``, ``"a and b"``, ``"a, b and c"``."""
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def ratio_range(ratios: list[float]) -> str:
    """``"a to b"`` of ratios, three significant digits."""
    lo, hi = min(ratios), max(ratios)
    return f"{float(sig(lo)):g} to {float(sig(hi)):g}"
