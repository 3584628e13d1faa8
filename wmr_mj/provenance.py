"""Provenance of a result: package versions and the git revision of the source tree.

Recorded in every ``metrics.json``, recording, campaign and generated document, so a result can be traced
back to the code and libraries that made it (and reproduced with the lock, ``.ci/lock.txt``).
"""

from __future__ import annotations

import hashlib
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["package_versions", "git_revision", "provenance", "source_digest", "version_text", "PACKAGES"]

#: Distributions whose versions are recorded (those absent are recorded as ``"not installed"``): every one
#: whose version can change a number (numpy, scipy, mujoco, numba), a recording (rerun-sdk, foxglove-sdk,
#: mcap, pyarrow) or a campaign (dask, distributed), and the scenario validation (pydantic).
PACKAGES = ("wmr-mj", "numpy", "scipy", "mujoco", "numba", "pydantic", "rerun-sdk", "foxglove-sdk", "mcap",
            "pyarrow", "dask", "distributed")
#: Module of a distribution whose ``__version__`` is read when it is imported already (cheaper than
#: parsing the distribution's metadata).
_MODULES = {"rerun-sdk": "rerun", "foxglove-sdk": "foxglove", "wmr-mj": "wmr_mj"}


def package_versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str]:
    """Installed version of each distribution in ``packages``, plus ``python``.

    Returns
    -------
    dict
        Distribution name -> version string.
    """
    out = {"python": platform.python_version()}
    for name in packages:
        mod = sys.modules.get(_MODULES.get(name, name.replace("-", "_")))
        version = getattr(mod, "__version__", None) if mod is not None else None
        if not isinstance(version, str):  # not imported yet, or no __version__: read the distribution
            try:
                version = metadata.version(name)
            except metadata.PackageNotFoundError:
                version = "not installed"
        out[name] = version
    return out


def provenance() -> dict:
    """What made a result: ``{"versions": package_versions(), "git": git_revision()}``.

    Returns
    -------
    dict
        ``versions``: distribution name -> version (with ``python``); ``git``: ``revision`` and ``dirty``.
    """
    return {"versions": package_versions(), "git": git_revision()}


def git_revision(path: Path | None = None) -> dict[str, str]:
    """The git commit of the source tree holding ``path`` (default: this package) and whether it is dirty.

    Returns
    -------
    dict
        ``{"revision": <40 hex digits or "unknown">, "dirty": "true" | "false" | "unknown"}``; ``"unknown"``
        when the package is not run from a git checkout or git is not installed.
    """
    where = Path(path) if path is not None else Path(__file__).resolve().parent
    out = {"revision": "unknown", "dirty": "unknown"}
    try:
        rev = subprocess.run(["git", "-C", str(where), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=10)
        if rev.returncode != 0:
            return out
        out["revision"] = rev.stdout.strip()
        st = subprocess.run(["git", "-C", str(where), "status", "--porcelain", "--untracked-files=no"],
                            capture_output=True, text=True, timeout=10)
        if st.returncode == 0:
            out["dirty"] = "true" if st.stdout.strip() else "false"
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def source_digest(roots, suffixes: tuple[str, ...] = (".py", ".toml", ".xml")) -> str:
    """SHA-256 of the files under the folders ``roots`` whose names end in ``suffixes`` (each named by its root's
    folder name and its path below it, with its bytes, in sorted order; a root inside another is counted once, as
    itself): equal digests, the same code and data, whether it runs from a git checkout (dirty or not) or from
    an installed wheel (which holds ``scenarios`` and ``mjcf`` inside ``wmr_mj``).

    Parameters
    ----------
    roots : iterable of path-like
        Folders to hash (those that do not exist are left out).
    suffixes : tuple of str
        File name endings to hash.

    Returns
    -------
    str
        64 hex digits (of nothing when no root exists).
    """
    h = hashlib.sha256()
    dirs = sorted({Path(r).resolve() for r in roots if Path(r).is_dir()}, key=lambda r: r.name)
    for root in dirs:
        inner = [d for d in dirs if d != root and root in d.parents]
        for f in sorted(p for p in root.rglob("*") if p.is_file() and p.name.endswith(suffixes)
                        and "__pycache__" not in p.parts and not any(d in p.parents for d in inner)):
            h.update(f"{root.name}/{f.relative_to(root).as_posix()}\0".encode())
            h.update(f.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


def version_text() -> str:
    """What ``wmr-mj --version`` prints: the wmr-mj version, the git revision when the package is a source
    tree's (a clone: ``pyproject.toml`` beside ``wmr_mj/``), the MuJoCo and Python versions; one per line."""
    v = package_versions(("wmr-mj", "mujoco"))
    tree = Path(__file__).resolve().parent.parent
    lines = [f"wmr-mj {v['wmr-mj']}"]
    if (tree / "pyproject.toml").is_file():
        g = git_revision(tree)
        if g["revision"] != "unknown":
            lines.append(f"git {g['revision']}" + (" (with uncommitted changes)" if g["dirty"] == "true" else ""))
    lines += [f"mujoco {v['mujoco']}", f"python {v['python']}"]
    return "\n".join(lines)
