"""The verdicts of the stress study (:class:`wmr_mj.checks.stress_report.StressStudy`), rules on its numbers.

Each function takes rows of the study and returns a verdict or the limit it finds; the thresholds are
the constants below, so a changed number changes the verdict.
"""

from __future__ import annotations

__all__ = ["BROKEN_DIST_M", "TRACKING_FACTOR", "run_verdict", "stable_range", "inductance_answer", "delay_answer",
           "limit_run"]

#: A COM error beyond this [m] is a failure of the path tracker (the robot is 0.69 m long).
BROKEN_DIST_M = 0.05
#: A stable run whose wheel-angle error exceeds this multiple of the unstressed run's does not track.
TRACKING_FACTOR = 10.0


def run_verdict(r: dict, ref: dict | None = None) -> str:
    """``"yes"`` (stable and tracking), ``"bounded, oscillating"`` (stable, but its wheel-angle error is over
    :data:`TRACKING_FACTOR` times that of the reference run ``ref``), ``"no (diverged)"`` or
    ``"no (error grows)"``, for a run of :func:`wmr_mj.checks.stress_limits.run_with`."""
    if not r["stable"]:
        return "no (diverged)" if not r["completed"] else "no (error grows)"
    if ref is not None and r["max_wheel_error_rad"] > TRACKING_FACTOR * ref["max_wheel_error_rad"]:
        return "bounded, oscillating"
    return "yes"


def limit_run(r: dict, eng: str, label: str) -> dict:
    """The run of engine ``eng`` in a limit row: ``r[eng]`` (inductance rows, ``label`` empty) or
    ``r[f"{label}_{eng}"]`` (delay rows, ``label`` the delay's kind)."""
    return r[eng] if label == "" else r[f"{label}_{eng}"]


def stable_range(kind_rows: list[dict], key_fn, label: str) -> list[tuple]:
    """Per engine ``(engine, largest swept value below the first unstable one, that first unstable one)``
    (None where there is none)."""
    out = []
    for eng in ("analytic", "mujoco"):
        first_bad = next((r for r in kind_rows if not limit_run(r, eng, label)["stable"]), None)
        stable = [key_fn(r) for r in kind_rows if limit_run(r, eng, label)["stable"]
                  and (first_bad is None or key_fn(r) < key_fn(first_bad))]
        out.append((eng, max(stable, default=None), key_fn(first_bad) if first_bad else None))
    return out


def inductance_answer(rows: list[dict]) -> tuple[float, float | None]:
    """``(largest L/R [ms] that tracks on both engines below the first that does not, that first or None)``."""
    ok = [r["tau_ms"] for r in rows if all(run_verdict(r[e], rows[0][e]) == "yes" for e in ("analytic", "mujoco"))]
    first_bad = next((r["tau_ms"] for r in rows if r["tau_ms"] not in ok), None)
    return max(t for t in ok if first_bad is None or t < first_bad), first_bad


def delay_answer(rows: list[dict], kind: str) -> tuple[float, float | None]:
    """``(largest ``kind`` delay [ms] stable on both engines below the first that is not, that first or None)``."""
    ok = [r["delay_ms"] for r in rows if r[f"{kind}_analytic"]["stable"] and r[f"{kind}_mujoco"]["stable"]]
    bad = next((r["delay_ms"] for r in rows if r["delay_ms"] not in ok), None)
    return max(d for d in ok if bad is None or d < bad), bad
