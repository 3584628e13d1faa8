"""A row of the controller league (one scenario, one controller, one engine) as one typed record: :class:`LeagueRow`,
each field with its unit and meaning; and the flat columns of the league table (:data:`TABLE_COLUMNS`, the
columns of :meth:`wmr_mj.api.League.to_arrow` besides the metrics).

The rows the league returns and ``league.json`` holds are the ``dict`` of :meth:`LeagueRow.as_dict` (the fields
in the order declared here; ``league.json`` without the fields marked ``in_json=False``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from wmr_mj.engines.metric_fields import quantity

__all__ = ["LeagueRow", "JSON_KEYS", "TABLE_COLUMNS"]


@dataclass(frozen=True, kw_only=True)
class LeagueRow:
    """One scenario, one controller, one engine of the league."""

    scenario: str = quantity("", "scenario name", group="id")
    description: str = quantity("", "the scenario's description", group="id")
    controller: str = quantity("", "controller kind: a shipped name, module.path:Class or file:path.py:Class",
                               group="id")
    engine: str = quantity("", "engine of the run: analytic or mujoco", group="id")
    sensors: str = quantity("", "the pose sensor of the run (odometry for a scenario without one)", group="id")
    metrics: dict = quantity("", "the run's metrics: the fields of RunMetrics (units and meanings there)",
                             group="result")
    certificate: dict = quantity("", "the controller's own certificate (certified: null when it has none)",
                                 group="result")
    params: dict = quantity("", "the controller's parameters as it reported them (gains, limits)", group="result")
    dir: str | None = quantity("", "folder of the entry's metrics.json and recordings (null without an output folder)",
                               group="files")
    stop_reason: str = quantity("", "the engine's reason for stopping early (empty when it ran to the end)",
                                group="run", in_json=False)

    def as_dict(self) -> dict:
        """The row as the league's ``dict``: every field, in declaration order."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


#: Keys of a row in ``league.json`` (``wmr-mj league --json``).
JSON_KEYS = tuple(f.name for f in dataclasses.fields(LeagueRow) if f.metadata.get("in_json", True))

_META = {f.name: f.metadata for f in dataclasses.fields(LeagueRow)}
#: The flat league table's columns before the metrics: ``(name, unit, meaning)``.
TABLE_COLUMNS = (
    *((k, _META[k]["unit"], _META[k]["doc"]) for k in ("scenario", "controller", "engine", "sensors")),
    ("completed", "", "the run reached its end time (the metric completed)"),
    ("certified", "", "the controller's own certificate holds (null when the controller has none)"),
)
