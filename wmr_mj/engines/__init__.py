"""Engines: a plant stepped under a controller, and what one run is made of and gives back.

- :mod:`~wmr_mj.engines.setup`: :class:`ClosedLoopSetup`, everything one run needs, precomputed from a
  scenario (reference at the ticks, design, feedforward, controller, start state);
- :mod:`~wmr_mj.engines.analytic`: the reduced model (eqs. 16, 19) in closed loop;
- :mod:`~wmr_mj.engines.tick_kernel`: RK4 of eq. (19) over a held voltage, the voltage quantum, the compiled
  tick loop of an SQS law (one run or a campaign batch);
- :mod:`~wmr_mj.engines.mujoco_engine`: the same controller on the MuJoCo plant;
- :mod:`~wmr_mj.engines.timeseries`, :mod:`~wmr_mj.engines.metrics`: the result of a run and its metrics.

May import: :mod:`wmr_mj.design`, :mod:`wmr_mj.scenario`, :mod:`wmr_mj.plant`, :mod:`wmr_mj.model`,
:mod:`controllers`, :mod:`wmr_mj.errors`. Never checks, recording, campaign or cli.
"""

from __future__ import annotations

from wmr_mj.errors import ConfigError
from wmr_mj.engines.base import Engine, Progress

__all__ = ["Engine", "Progress", "get_engine", "ENGINES"]

ENGINES = ("analytic", "mujoco")


def get_engine(name: str) -> Engine:
    """The engine called ``name`` (``analytic`` or ``mujoco``)."""
    if name == "analytic":
        from wmr_mj.engines.analytic import AnalyticEngine

        return AnalyticEngine()
    if name == "mujoco":
        from wmr_mj.engines.mujoco_engine import MujocoEngine

        return MujocoEngine()
    raise ConfigError(f"--engine: {name!r} is not one of {', '.join(ENGINES)}")
