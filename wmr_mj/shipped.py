"""The folders shipped with the package: ``scenarios/`` (scenario and campaign files) and ``mjcf/``.

In a source tree (a clone, where ``pyproject.toml`` sits beside ``wmr_mj/``) they are the top-level
folders of the tree, so that tests and commands run from a clone use the tree's files; in an installed
package they are the package data ``wmr_mj.scenarios`` and ``wmr_mj.mjcf``.
"""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

__all__ = ["shipped_dir", "shipped_names", "not_shipped", "shipped_hint"]

_TREE = Path(__file__).resolve().parent.parent


def shipped_dir(name: str) -> Path:
    """Folder ``name`` (``"scenarios"`` or ``"mjcf"``) of the source tree, else of the installed package."""
    if name not in ("scenarios", "mjcf"):
        raise ValueError(f"name: must be 'scenarios' or 'mjcf', got {name!r}")
    tree = _TREE / name
    if (_TREE / "pyproject.toml").is_file() and tree.is_dir():
        return tree
    return Path(str(resources.files(f"wmr_mj.{name}")))


def shipped_names(folder: str = "scenarios") -> list[str]:
    """The names of the shipped ``.toml`` files of ``folder`` (``"scenarios"`` or ``"scenarios/campaigns"``), sorted."""
    top, _, sub = folder.partition("/")
    d = shipped_dir(top) / sub if sub else shipped_dir(top)
    return sorted(p.stem for p in d.glob("*.toml"))


def not_shipped(given: str, what: str, folder: str = "scenarios") -> str:
    """The message for ``given``, neither a file nor a shipped ``what`` (``"scenario"``, ``"campaign"``): "file not
    found" for a path (a name with a suffix or a folder), else that it is neither; then the nearest shipped name
    (:func:`difflib.get_close_matches`) when one is close, and the shipped names."""
    p = Path(given)
    head = f"file not found: {given}" if p.suffix or p.name != given else f"{given!r} is neither a file nor a shipped {what}"
    return f"{head}{shipped_hint(given, what, folder)}"


def shipped_hint(given: str, what: str, folder: str = "scenarios") -> str:
    """``"; did you mean 'NAME'? (shipped WHATs: ...)"``: the shipped name nearest to ``given``'s stem
    (:func:`difflib.get_close_matches`, when one is close) and every shipped name of ``folder``."""
    names = shipped_names(folder)
    near = difflib.get_close_matches(Path(given).stem, names, n=1)
    return (f"; did you mean {near[0]!r}?" if near else "") + f" (shipped {what}s: {', '.join(names)})"
