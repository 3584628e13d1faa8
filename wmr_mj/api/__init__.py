"""The Python API of wmr-mj, the public face of the package (``import wmr_mj as wm``; layer 9 of
``docs/architecture.md``, below the CLI, above the checks and recordings).

- :mod:`~wmr_mj.api.scenarios`: :func:`load_scenario` by name or path with dot-path overrides;
- :mod:`~wmr_mj.api.designs`: :func:`design`, the SQS design with its certificates (:class:`Design`);
- :mod:`~wmr_mj.api.runs`: :func:`run` on the analytic engine, MuJoCo or both (:class:`Run`);
- :mod:`~wmr_mj.api.series`: :class:`Series`, the named time series of a run or a recording;
- :mod:`~wmr_mj.api.recordings`: :func:`read_recording` of a ``run.mcap`` (:class:`Recording`);
- :mod:`~wmr_mj.api.comparisons`: :func:`compare`, model against physics (:class:`Comparison`);
- :mod:`~wmr_mj.api.sweeps`: :func:`sweep`, a robustness campaign, its rows as a table (:class:`Sweep`);
- :mod:`~wmr_mj.api.leagues`: :func:`league`, controllers side by side (:class:`League`);
- :mod:`~wmr_mj.api.controller_catalog`: :func:`controllers`, the shipped controllers (:class:`ControllerInfo`).

Library manners: bad input raises :class:`~wmr_mj.errors.ConfigError` (``error.key`` names the key);
warnings go through :mod:`warnings` as :class:`~wmr_mj.errors.WmrWarning`; nothing is printed, no
progress bar is drawn unless asked for, no file is written unless ``out`` is given, and nothing global
(signal handlers, MuJoCo callbacks, logging, Dask's configuration) is changed outside a call. A controller of
your own runs with ``run(..., controller=MyController)`` (a :class:`controllers.Controller` subclass). Plants
are stressed through scenario keys (``[plant]``, ``[terrain]``: ``load_scenario(..., overrides=...)``); there is
no plant object.

May import: every layer below (lazily, inside the functions, so that ``import wmr_mj`` stays light).
"""

from wmr_mj.api.comparisons import Comparison, compare
from wmr_mj.api.controller_catalog import ControllerInfo, controllers
from wmr_mj.api.designs import Design, design
from wmr_mj.api.recordings import Recording, read_recording
from wmr_mj.api.runs import Interrupted, Run, run
from wmr_mj.api.scenarios import load_scenario
from wmr_mj.api.series import COLUMNS, Series
from wmr_mj.api.leagues import League, league
from wmr_mj.api.sweeps import Sweep, sweep

__all__ = ["load_scenario", "design", "run", "compare", "read_recording", "sweep", "league", "controllers", "Design",
           "Run", "Series", "Recording", "Comparison", "Sweep", "League", "ControllerInfo", "Interrupted", "COLUMNS"]
