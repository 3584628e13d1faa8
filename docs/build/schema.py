"""``scenarios/scenario.schema.json``, the JSON Schema of scenario files
(:func:`wmr_mj.scenario.schema.scenario_json_schema_text`): ``python -m docs.build schema``."""

from __future__ import annotations

from pathlib import Path

from docs.build.sections import update_document

__all__ = ["build", "COMMAND", "DOCUMENT"]

COMMAND = "python -m docs.build schema"
DOCUMENT = Path("scenarios/scenario.schema.json")


def build(check: bool, progress=None, out: Path = DOCUMENT) -> list:
    """Write the schema, or (``check``) compare the file with it."""
    from wmr_mj.scenario.schema import scenario_json_schema_text

    return [update_document(out, scenario_json_schema_text(), check=check, what="schema")]
