"""wmr-mj: a MuJoCo physics-based validation testbed for controllers of nonholonomic wheeled mobile robots.

The Python API (``import wmr_mj as wm``)::

    import wmr_mj as wm

    sc = wm.load_scenario("paper_circle", overrides={"simulation.duration_s": 10})
    d = wm.design(sc)                       # SQS gain K, W, gamma and certificates
    r = wm.run(sc, engine="both")           # metrics and time series of both engines
    r.metrics["mujoco"]["max_dist_m"], r.paper["max_dist_m"]
    df = r.series["mujoco"].to_pandas()     # one row per control tick
    s = wm.sweep("offsets_circle")          # a robustness campaign: s.to_pandas() has a row per sample
    lg = wm.league("paper_circle", ["sqs", "lqr"])   # controllers side by side: lg.to_pandas()
    wm.controllers()["lqr"].params          # the shipped controllers and their parameters

Every public name is in ``__all__``; everything else (the subpackages ``wmr_mj.model``, ``wmr_mj.engines``,
...) is internal and may move. Importing the package is light: numpy, MuJoCo and the recording libraries
load on first use. Errors are :class:`ConfigError` (with the offending ``key``), warnings
:class:`WmrWarning`.

Note: ``wm.design`` and ``wm.league`` are the functions :func:`wmr_mj.api.designs.design` and
:func:`wmr_mj.api.leagues.league`, also after the internal subpackages ``wmr_mj.design`` and ``wmr_mj.league``
have been imported (``from wmr_mj.design import ...`` still reaches the subpackage).
"""

from __future__ import annotations

import sys
import types

from wmr_mj.errors import ConfigError, WmrWarning

__version__ = "0.1.0"

__all__ = ["load_scenario", "design", "run", "compare", "read_recording", "sweep", "league", "controllers", "Scenario",
           "Design", "Run", "Series", "Recording", "Comparison", "Sweep", "League", "ControllerInfo", "ConfigError",
           "WmrWarning", "Interrupted", "__version__"]

#: Public name -> module it lives in (imported on first use).
_LAZY = {
    "load_scenario": "wmr_mj.api.scenarios", "design": "wmr_mj.api.designs", "run": "wmr_mj.api.runs",
    "compare": "wmr_mj.api.comparisons", "read_recording": "wmr_mj.api.recordings", "Design": "wmr_mj.api.designs",
    "Run": "wmr_mj.api.runs", "Series": "wmr_mj.api.series", "Recording": "wmr_mj.api.recordings",
    "Comparison": "wmr_mj.api.comparisons", "Interrupted": "wmr_mj.api.runs", "Scenario": "wmr_mj.scenario.loading",
    "sweep": "wmr_mj.api.sweeps", "Sweep": "wmr_mj.api.sweeps", "league": "wmr_mj.api.leagues",
    "League": "wmr_mj.api.leagues", "controllers": "wmr_mj.api.controller_catalog",
    "ControllerInfo": "wmr_mj.api.controller_catalog",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        if name not in _SHADOWED:  # those are served by the properties below
            globals()[name] = value
        return value
    raise AttributeError(f"module 'wmr_mj' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))


#: Public functions named like an internal subpackage (``wmr_mj.design``, ``wmr_mj.league``): the import system
#: binds a subpackage to the package's attribute once one of its modules is imported; the API function stays.
_SHADOWED = ("design", "league")


def _function_property(name: str) -> property:
    def get(self):
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        self.__dict__[name] = value  # for tools that read the module's namespace (pdoc, help)
        return value

    def set_(self, value):  # the import system binding the subpackage of that name: keep the function
        pass

    return property(get, set_, doc=f"The API function ``{name}`` (not the internal subpackage of that name).")


class _Package(types.ModuleType):
    """The package module: ``wmr_mj.design`` and ``wmr_mj.league`` stay the API functions when the import system
    binds the internal subpackages of those names to the package (it sets the attribute after importing a
    submodule)."""

    design = _function_property("design")
    league = _function_property("league")


sys.modules[__name__].__class__ = _Package
