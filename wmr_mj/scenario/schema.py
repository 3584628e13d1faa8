"""The JSON Schema of scenario files (``wmr-mj schema``), for editors and for checking files by hand.

Generated from the pydantic models of :mod:`wmr_mj.scenario.sections` and tidied for TOML: TOML has
no null, so the "or null" of optional keys is dropped (an optional key is simply left out), and the
titles pydantic derives from field names are dropped in favour of the descriptions. Editors use it
through a directive on the first line of a scenario file (Taplo, Even Better TOML)::

    #:schema ./scenario.schema.json

The shipped copy is ``scenarios/scenario.schema.json``; ``tests/scenario/test_scenario_schema.py`` checks that
it equals this function's output and that every shipped scenario validates against it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from wmr_mj.errors import ConfigError

from wmr_mj.scenario.sections import ScenarioFile

__all__ = ["scenario_json_schema", "scenario_json_schema_text", "schema_file_is_current", "write_schema_file",
           "SCHEMA_FILE_NAME"]

#: Name of the schema file shipped beside the scenarios.
SCHEMA_FILE_NAME = "scenario.schema.json"


def _tidy(node: Any) -> Any:
    """Drop null alternatives, null defaults and derived titles, recursively."""
    if isinstance(node, list):
        return [_tidy(x) for x in node]
    if not isinstance(node, dict):
        return node
    out = {k: (_tidy(v) if k != "properties" else {n: _tidy(x) for n, x in v.items()})
           for k, v in node.items() if k != "title"}
    if "anyOf" in out:
        alts = [a for a in out["anyOf"] if a != {"type": "null"}]
        if len(alts) == 1:
            del out["anyOf"]
            out = {**alts[0], **out}
        else:
            out["anyOf"] = alts
    if "default" in out and out["default"] is None:
        del out["default"]
    return out


def scenario_json_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a scenario file."""
    schema = _tidy(ScenarioFile.model_json_schema())
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": "wmr-mj scenario",
            **{k: v for k, v in schema.items() if k != "title"}}


def scenario_json_schema_text() -> str:
    """:func:`scenario_json_schema` as the text of ``scenario.schema.json`` (stable key order, newline at the end)."""
    return json.dumps(scenario_json_schema(), indent=2) + "\n"


def schema_file_is_current(path: str | Path) -> bool:
    """Whether the file ``path`` holds exactly :func:`scenario_json_schema_text` (ConfigError if it is no file)."""
    f = Path(path)
    if not f.is_file():
        raise ConfigError(f"--check: {f} is not a file", key="--check")
    return f.read_text(encoding="utf-8") == scenario_json_schema_text()


def write_schema_file(path: str | Path, force: bool = False) -> Path:
    """Write the schema to ``path`` through a temporary file and a rename; an existing file only with ``force``."""
    f = Path(path)
    if f.exists() and not force:
        raise ConfigError(f"--out: {f} exists; pass --force to overwrite it", key="--out")
    tmp = f.with_name(f".{f.name}.partial")
    try:
        tmp.write_text(scenario_json_schema_text(), encoding="utf-8")
        tmp.replace(f)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ConfigError(f"--out: cannot write {f}: {e.strerror or e}", key="--out") from None
    return f
