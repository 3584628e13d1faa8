"""One-line messages for scenario errors: a pydantic :class:`~pydantic.ValidationError` as a
:class:`~wmr_mj.errors.ConfigError` that names the key and says what is allowed.

The key is the dotted path of the value (``simulation.duration_s``, ``mujoco.solref[1]``,
``mujoco.bodies.chassis.mass_kg``); the allowed range is the whole interval of the key
(``must be in (0, 1e+05], got -1``), read from the model's own constraints, so the message
states the real bounds.
"""

from __future__ import annotations

import math
import types
from typing import Annotated, Any, Union, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from wmr_mj.errors import ConfigError
from wmr_mj.scenario.types import MAX_MAGNITUDE

__all__ = ["config_error", "dotted", "field_constraints", "bounds_of", "interval_of"]

_TYPE_WORDS = {
    "float_type": "a number", "float_parsing": "a number", "int_type": "a whole number", "int_parsing": "a whole number",
    "int_from_float": "a whole number", "string_type": "a string", "bool_type": "true or false",
    "bool_parsing": "true or false", "list_type": "a list", "dict_type": "a table", "model_type": "a table",
    "model_attributes_type": "a table", "tuple_type": "a list",
}


def dotted(loc: tuple) -> str:
    """``("mujoco", "solref", 1)`` -> ``"mujoco.solref[1]"``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _type_name(v: Any) -> str:
    return {bool: "boolean", int: "integer", float: "number", str: "string", list: "list",
            dict: "table"}.get(type(v), type(v).__name__)


def _strip_optional(ann: Any) -> Any:
    if get_origin(ann) in (Union, types.UnionType):
        args = [a for a in get_args(ann) if a is not type(None)]
        return args[0] if len(args) == 1 else ann
    return ann


def field_constraints(ann: Any) -> tuple[Any, list]:
    """The type inside ``Annotated``/``Optional`` wrappers and the constraints met on the way."""
    found: list = []
    while True:
        ann = _strip_optional(ann)
        if get_origin(ann) is Annotated:
            base, *meta = get_args(ann)
            for m in meta:
                found += m.metadata if isinstance(m, FieldInfo) else [m]
            ann = base
        else:
            return ann, found


def bounds_of(model: type[BaseModel] | None, loc: tuple) -> tuple[Any, Any, bool, bool] | None:
    """``(lo, hi, lo_open, hi_open)`` of the number at ``loc`` inside ``model``, or ``None``."""
    ann: Any = model
    found: list = []
    for part in loc:
        if isinstance(part, str):
            if not (isinstance(ann, type) and issubclass(ann, BaseModel)) or part not in ann.model_fields:
                return None
            f = ann.model_fields[part]
            ann, found = field_constraints(f.annotation)
            found = list(f.metadata) + found
        else:  # a list index
            if get_origin(ann) is not list:
                return None
            ann, found = field_constraints(get_args(ann)[0])
    return interval_of(found)


def interval_of(found: list) -> tuple[Any, Any, bool, bool]:
    """``(lo, hi, lo_open, hi_open)`` of the ``annotated_types`` bounds in ``found`` (``None``: unbounded);
    the innermost type's bounds come first, the key's own last: the last one wins."""
    lo = hi = None
    lo_open = hi_open = False
    for m in found:
        if isinstance(m, at.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, at.Ge):
            lo, lo_open = m.ge, False
        elif isinstance(m, at.Lt):
            hi, hi_open = m.lt, True
        elif isinstance(m, at.Le):
            hi, hi_open = m.le, False
    return lo, hi, lo_open, hi_open


def _range_text(b: tuple, v: Any) -> str:
    lo, hi, lo_open, hi_open = b
    capped_lo = lo is None or lo <= -MAX_MAGNITUDE
    capped_hi = hi is None or hi >= MAX_MAGNITUDE
    beyond_cap = isinstance(v, (int, float)) and abs(v) > MAX_MAGNITUDE
    if capped_lo and capped_hi:
        return f"|value| <= {MAX_MAGNITUDE:g}"
    if capped_hi and not beyond_cap:
        return f"> {lo:g}" if lo_open else f">= {lo:g}"
    if capped_lo and not beyond_cap:
        return f"< {hi:g}" if hi_open else f"<= {hi:g}"
    lo_t = f"{'(' if lo_open else '['}{lo:g}" if lo is not None else "(-inf"
    hi_t = f"{hi:g}{')' if hi_open else ']'}" if hi is not None else "inf)"
    return f"in {lo_t}, {hi_t}"


def _matrix_shape(model: type[BaseModel] | None, loc: tuple) -> tuple[int, int] | None:
    """``(rows, cols)`` when the key at ``loc`` (list indices dropped) is a matrix (a list of lists)."""
    ann: Any = model
    for part in (p for p in loc if isinstance(p, str)):
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)) or part not in ann.model_fields:
            return None
        f = ann.model_fields[part]
        ann, outer = field_constraints(f.annotation)
        outer = list(f.metadata) + outer
    if get_origin(ann) is not list:
        return None
    row, inner = field_constraints(get_args(ann)[0])
    if get_origin(row) is not list:
        return None
    rows = next((m.min_length for m in outer if isinstance(m, at.Len)), None)
    cols = next((m.min_length for m in inner if isinstance(m, at.Len)), None)
    return (rows, cols) if rows and cols else None


def _message(err: dict, model: type[BaseModel] | None, loc: tuple) -> str:
    kind, v, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    if kind == "finite_number":
        return f"must be finite, got {v!r}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        if isinstance(v, float) and not math.isfinite(v):
            return f"must be finite, got {v!r}"
        b = bounds_of(model, loc)
        if b is None or all(x is None for x in b[:2]):
            op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}[kind]
            bound = next(iter(ctx.values()))
            return f"must be {op} {bound:g}, got {v!r}"
        return f"must be {_range_text(b, v)}, got {v!r}"
    if kind in _TYPE_WORDS:
        return f"must be {_TYPE_WORDS[kind]}, got {_type_name(v)} {v!r}"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected', '').replace(' or ', ', ')}, got {v!r}"
    if kind in ("too_short", "too_long", "list_type") and _matrix_shape(model, loc):
        r, c = _matrix_shape(model, loc)
        return f"must be a {r}x{c} matrix (a list of {r} lists of {c} numbers)"
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        return f"must be a list of {n} values, got {len(v) if hasattr(v, '__len__') else v!r}"
    if kind == "missing":
        return "is required"
    if kind == "value_error":
        return err["msg"].removeprefix("Value error, ")
    return err["msg"]


def config_error(err: dict, model: type[BaseModel], loc: tuple | None = None, prefix: tuple = (),
                 allowed: list[str] | None = None) -> ConfigError:
    """One error of a :class:`ValidationError` (an item of ``exc.errors()``) as a one-line ConfigError.

    Parameters
    ----------
    err : dict
        The error, as pydantic reports it.
    model : pydantic model class whose data was validated
    loc : location of the error inside ``model``'s data (default ``err["loc"]``)
    prefix : key path of ``model``'s data inside the file (e.g. ``("reference",)``)
    allowed : for an unknown key, the keys allowed in its table (default: the fields of its model)
    """
    loc = tuple(err["loc"]) if loc is None else loc
    key = dotted(prefix + loc)
    if err["type"] == "extra_forbidden":
        parent = loc[:-1]
        if allowed is None:
            m: Any = model
            dict_key = False
            for part in parent:
                if dict_key:  # a name in a table of tables: m is already the model of its value
                    dict_key = False
                    continue
                if not (isinstance(m, type) and issubclass(m, BaseModel)) or part not in m.model_fields:
                    m = None
                    break
                m = field_constraints(m.model_fields[part].annotation)[0]
                if get_origin(m) is dict:
                    m, dict_key = get_args(m)[1], True
            allowed = list(m.model_fields) if isinstance(m, type) and issubclass(m, BaseModel) else []
        where = f"in [{dotted(prefix + parent)}]" if prefix + parent else "at the top level"
        return ConfigError(f"{key}: unknown key {where}; allowed: {', '.join(sorted(allowed)) or '(none)'}")
    if err["type"] in ("too_short", "too_long", "list_type") and _matrix_shape(model, loc):
        key = dotted(prefix + tuple(p for p in loc if isinstance(p, str)))
    return ConfigError(f"{key}: {_message(err, model, loc)}")
