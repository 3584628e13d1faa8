"""Provenance of a run: package versions and the git revision of the source tree.

Recorded with every recording so a run can be traced back to the code and libraries that made it.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["package_versions", "git_revision", "version_text", "PACKAGES"]

#: Distributions whose versions are recorded (those absent are recorded as ``"not installed"``).
PACKAGES = ("wmr-mj", "numpy", "scipy", "mujoco", "rerun-sdk", "foxglove-sdk", "mcap")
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
