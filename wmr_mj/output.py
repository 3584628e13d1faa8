"""Output of runs and commands: JSON of numpy values, atomic files, output folders, the progress bar.

Shared by the Python API (:mod:`wmr_mj.api`), the commands of :mod:`wmr_mj.cli` and the modules that
implement them. :class:`OutputFolder` is how a run claims its folder: only once the run starts, atomically
(two runs never share one), and with ``replace`` (``--force``) leaving only the new run's files.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from pathlib import Path
from typing import Literal

import numpy as np

from wmr_mj.errors import ConfigError

__all__ = ["jsonable", "write_json_atomic", "ProgressBar", "progress_enabled", "prepare_out_dir", "OutputFolder",
           "default_run_dir", "IfExists"]

#: What to do when the output folder holds files: refuse, replace them by the new run's, or pick a new name.
IfExists = Literal["error", "replace", "new"]


def jsonable(x):
    """``x`` with numpy arrays and scalars turned into lists and Python numbers (for ``json``)."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, dict):
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    return x


def write_json_atomic(path: Path, obj) -> None:
    """Write JSON to ``path`` through a temporary file and a rename (never half-written): when the write or the
    rename fails (a full disk, a signal), ``path`` keeps what it held and the temporary file is removed."""
    tmp = path.with_name(f".{path.name}.partial")
    text = json.dumps(jsonable(obj), indent=2) + "\n"
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


class ProgressBar:
    """A one-line progress bar on stderr; silent when ``enabled`` is false."""

    def __init__(self, label: str, enabled: bool):
        self.label, self.enabled, self._last = label, enabled, -1

    def __call__(self, frac: float) -> None:
        if not self.enabled:
            return
        pct = int(frac * 100)
        if pct == self._last:
            return
        self._last = pct
        n = pct // 4
        sys.stderr.write(f"\r{self.label} [{'#' * n}{'.' * (25 - n)}] {pct:3d}%")
        if pct >= 100:
            sys.stderr.write("\n")
        sys.stderr.flush()


def progress_enabled(args) -> bool:
    """A progress bar shows on a terminal, and not under ``--json``."""
    return (not getattr(args, "json", False)) and sys.stderr.isatty()


def prepare_out_dir(out: str | None, scenario_name: str, engine: str, force: bool) -> Path:
    """The output folder: ``out``, or ``runs/<scenario>-<engine>-<time>``; refuses one holding files
    unless ``force``."""
    if out is None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        d = Path("runs") / f"{scenario_name}-{engine}-{stamp}"
    else:
        d = Path(out)
    if d.exists() and not d.is_dir():
        raise ConfigError(f"--out: {d} exists and is not a directory")
    if d.exists() and any(d.iterdir()) and not force:
        raise ConfigError(f"--out: {d} already holds files; pass --force to overwrite them")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"--out: cannot create {d}: {e.strerror or e}") from None
    return d


def default_run_dir(scenario_name: str, engine: str, root: str | Path = "runs") -> Path:
    """The default folder of a run, ``runs/<scenario>-<engine>-<local time to the second>``.

    Two runs started in the same second get the same name here; :class:`OutputFolder` with
    ``if_exists="new"`` then gives the second one a suffix (``-2``, ``-3``, ...).
    """
    return Path(root) / f"{scenario_name}-{engine}-{time.strftime('%Y%m%d-%H%M%S')}"


def _holds_files(d: Path) -> bool:
    try:
        return any(d.iterdir())
    except OSError:
        return False


class OutputFolder:
    """The folder one run writes into: checked before the run, claimed when it starts, published at its end.

    Parameters
    ----------
    path : str or Path
        The folder asked for.
    if_exists : {"error", "replace", "new"}
        When ``path`` holds files: ``"error"`` refuses (:class:`~wmr_mj.errors.ConfigError` naming ``key``);
        ``"replace"`` writes the new run into a hidden sibling and swaps it in at :meth:`publish`, so that
        only the new run's files are left and the old run survives a new one that fails before writing
        its metrics; ``"new"`` claims ``path``, else ``path-2``, ``path-3``, ... (for default names).
    key : str
        The argument named in errors (``"--out"`` on the command line, ``"out"`` in the API).

    Notes
    -----
    Nothing is created by the constructor or :meth:`check`; :meth:`claim` creates the folder with
    :func:`os.mkdir` (atomic: of two runs claiming one name, one gets it, the other the next name).
    """

    def __init__(self, path: str | Path, if_exists: IfExists = "error", key: str = "out"):
        if if_exists not in ("error", "replace", "new"):
            raise ConfigError(f"if_exists: must be 'error', 'replace' or 'new', got {if_exists!r}", key="if_exists")
        self.requested = Path(path)
        self.if_exists = if_exists
        self.key = key
        self.path: Path | None = None  # where files are being written (claimed)
        self.final: Path | None = None  # where they will be once published
        self._created = False
        self._swap = False

    def check(self) -> None:
        """Refuse, before any work, a folder that cannot be used (raises :class:`~wmr_mj.errors.ConfigError`)."""
        d = self.requested
        if d.exists() and not d.is_dir():
            raise ConfigError(f"{d} exists and is not a directory", key=self.key)
        if self.if_exists == "error" and d.is_dir() and _holds_files(d):
            hint = "pass --force to overwrite them" if self.key == "--out" else "pass if_exists='replace' to replace them"
            raise ConfigError(f"{d} already holds files; {hint}", key=self.key)
        # the nearest existing folder must take a new entry: probed by making and removing one (permission
        # bits say nothing for root, nor for /proc or a read-only mount)
        parent = next((p for p in [d, *d.parents] if p.exists()), Path("."))
        if not parent.is_dir():
            raise ConfigError(f"cannot create {d}: {parent} is not a directory", key=self.key)
        try:
            os.rmdir(tempfile.mkdtemp(prefix=".wmr-mj-probe-", dir=parent))
        except OSError as e:
            raise ConfigError(f"cannot create {d}: {parent} is not writable ({e.strerror or e})", key=self.key) from None

    def claim(self) -> Path:
        """Create the folder to write into and return it (for ``"replace"`` of a folder holding files: a
        hidden sibling). Call when the run starts, after every early check passed."""
        self.check()
        d = self.requested
        try:
            d.parent.mkdir(parents=True, exist_ok=True)
            if self.if_exists == "new":
                for i in range(1, 10000):
                    cand = d if i == 1 else d.with_name(f"{d.name}-{i}")
                    try:
                        os.mkdir(cand)
                    except FileExistsError:
                        continue
                    self.path = self.final = cand
                    self._created = True
                    return cand
                raise ConfigError(f"no free folder name beside {d}", key=self.key)
            if self.if_exists == "replace" and d.is_dir() and _holds_files(d):
                tmp = d.with_name(f".{d.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}")
                os.mkdir(tmp)
                self.path, self.final, self._created, self._swap = tmp, d, True, True
                return tmp
            try:
                os.mkdir(d)
                self._created = True
            except FileExistsError:
                if not d.is_dir():
                    raise ConfigError(f"{d} exists and is not a directory", key=self.key) from None
                if self.if_exists == "error" and _holds_files(d):
                    raise ConfigError(f"{d} already holds files (written meanwhile by another run)", key=self.key) from None
        except OSError as e:
            raise ConfigError(f"cannot create {d}: {e.strerror or e}", key=self.key) from None
        self.path = self.final = d
        return d

    def publish(self) -> Path:
        """The run wrote its results: for ``"replace"``, swap the new folder in for the old one (the old
        one is moved aside first and deleted last). Returns the final folder."""
        if not self._swap:
            return self.path
        d, tmp = self.final, self.path
        old = d.with_name(f".{d.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}")
        os.rename(d, old)
        try:
            os.rename(tmp, d)
        except OSError:
            os.rename(old, d)  # put the old run back; the new one stays in its hidden sibling
            raise
        shutil.rmtree(old, ignore_errors=True)
        self.path, self._swap = d, False
        return d

    def abandon(self) -> None:
        """The run failed before writing its results: remove the folder if this object created it and it
        holds nothing of value (the hidden sibling of ``"replace"`` is removed with what it holds)."""
        if self.path is None or not self._created:
            return
        if self._swap:
            shutil.rmtree(self.path, ignore_errors=True)
        elif not _holds_files(self.path):
            try:
                self.path.rmdir()
            except OSError:
                pass
        self.path = None

    def final_path(self, p: str | Path) -> Path:
        """Where a file written at ``p`` (inside :attr:`path`) is once the folder is published."""
        p = Path(p)
        if self.path is None or self.final is None:
            return p
        try:
            return self.final / p.relative_to(self.path)
        except ValueError:
            return p
