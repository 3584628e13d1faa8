"""Which controller drove each robot of a recording: the kind and parameters a run's engines stored in
``TimeSeries.info["extras"]`` (``controller_kind``, ``controller_params``; :mod:`wmr_mj.engines.run_extras`).

Written into the MCAP (metadata records ``wmr_mj.run`` and ``wmr_mj.engine.<robot>``: ``controller_kind``,
``controller_params`` as JSON) and into the Rerun recording (the recording property ``wmr_mj_controller``:
parallel lists ``robot``, ``kind``, ``params`` (JSON), one entry per robot, i.e. per entity ``world/<robot>``),
so that a recording says what it shows, also with several controllers side by side.
"""

from __future__ import annotations

import json

from wmr_mj.output import jsonable

__all__ = ["controller_of", "controller_fields", "controllers_in_metadata", "CONTROLLER_PROPERTY"]

#: Name of the Rerun recording property that lists the robots' controllers.
CONTROLLER_PROPERTY = "wmr_mj_controller"


def controller_of(ts) -> tuple[str, dict] | None:
    """``(kind, params)`` of the controller that ran ``ts`` (a TimeSeries), ``None`` if the engine did not say."""
    extras = ts.info.get("extras", {}) if isinstance(ts.info, dict) else {}
    kind = extras.get("controller_kind")
    if not kind:
        return None
    return str(kind), jsonable(dict(extras.get("controller_params") or {}))


def controller_fields(plans) -> dict[str, list[str]]:
    """``{"robot": [...], "kind": [...], "params": [JSON, ...]}`` over the plans (LogPlans) whose runs say their
    controller; empty lists when none does."""
    out: dict[str, list[str]] = {"robot": [], "kind": [], "params": []}
    for p in plans:
        c = controller_of(p.ts)
        if c is not None:
            out["robot"].append(p.engine)
            out["kind"].append(c[0])
            out["params"].append(json.dumps(c[1], sort_keys=True, default=str))
    return out


def controllers_in_metadata(metadata: dict[str, dict[str, str]]) -> dict[str, dict]:
    """Robot -> ``{"kind", "params"}`` from an MCAP's metadata records (``wmr_mj.engine.<robot>``, else the run's
    ``wmr_mj.run`` for every robot); empty when the metadata holds no controller records."""
    def one(md: dict) -> dict | None:
        if not md.get("controller_kind"):
            return None
        try:
            params = json.loads(md.get("controller_params") or "{}")
        except json.JSONDecodeError:
            params = {}
        return {"kind": md["controller_kind"], "params": params}

    run = one(metadata.get("wmr_mj.run", {}))
    out = {}
    for name, md in metadata.items():
        if name.startswith("wmr_mj.engine."):
            c = one(md) or run
            if c is not None:
                out[name[len("wmr_mj.engine."):]] = c
    return out
