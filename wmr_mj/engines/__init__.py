"""Engines run a :class:`~wmr_mj.closed_loop.ClosedLoopSetup` and return a :class:`~wmr_mj.timeseries.TimeSeries`."""

from __future__ import annotations

from ..errors import ConfigError
from .base import Engine, Progress

__all__ = ["Engine", "Progress", "get_engine", "ENGINES"]

ENGINES = ("analytic", "mujoco")


def get_engine(name: str) -> Engine:
    """The engine called ``name`` (``analytic`` or ``mujoco``)."""
    if name == "analytic":
        from .analytic import AnalyticEngine

        return AnalyticEngine()
    if name == "mujoco":
        from .mujoco_engine import MujocoEngine

        return MujocoEngine()
    raise ConfigError(f"--engine: {name!r} is not one of {', '.join(ENGINES)}")
