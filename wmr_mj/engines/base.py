"""The engine interface shared by the analytic and the MuJoCo engine."""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Protocol

if TYPE_CHECKING:  # for the annotations only: importing the setup would load the design (scipy)
    from wmr_mj.engines.setup import ClosedLoopSetup
    from wmr_mj.engines.timeseries import TimeSeries

__all__ = ["Engine", "Progress", "DIVERGED_RATE_RAD_S"]

#: A wheel faster than this [rad/s] means the closed loop went unstable; the run stops there.
DIVERGED_RATE_RAD_S = 1.0e4

#: Called now and then with the fraction of the run done (0..1).
Progress = Callable[[float], None]


class Engine(Protocol):
    """A plant stepped under the controller of a :class:`ClosedLoopSetup`.

    ``run`` holds each voltage over one control period (zero-order hold), returns one
    row per control tick, and on ``KeyboardInterrupt`` or divergence returns the rows that
    ran with ``completed=False`` (the caller decides whether to re-raise).
    """

    name: str

    def run(self, setup: ClosedLoopSetup, progress: Progress | None = None) -> TimeSeries:  # pragma: no cover
        ...
