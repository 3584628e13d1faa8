"""The locked environment: the versions pinned by ``.ci/lock.txt`` (made by ``bash .ci/lock``), which CI installs
and the committed documents and fingerprints were made with."""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path

LOCK = Path(__file__).resolve().parents[1] / ".ci" / "lock.txt"
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;\\]+)")


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def locked_versions(lock: Path = LOCK) -> dict[str, str]:
    """Distribution name (normalised, PEP 503) -> pinned version, for every ``name==version`` line of the lock."""
    out = {}
    for line in lock.read_text(encoding="utf-8").splitlines():
        m = _PIN.match(line)
        if m:
            out[_normal(m.group(1))] = m.group(2)
    return out


def drift(lock: Path = LOCK) -> dict[str, tuple[str, str]]:
    """Each locked distribution whose installed version differs: name -> (installed or "not installed", locked)."""
    out = {}
    for name, pinned in locked_versions(lock).items():
        try:
            have = metadata.version(name)
        except metadata.PackageNotFoundError:
            have = "not installed"
        if have != pinned:
            out[name] = (have, pinned)
    return out


def describe(d: dict[str, tuple[str, str]]) -> str:
    return ", ".join(f"{n} {have} (lock: {want})" for n, (have, want) in sorted(d.items()))
