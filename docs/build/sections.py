"""Generated Markdown documents: write them, or ``--check`` that the committed text is what the generator makes.

Two kinds of generated text (every document is built by ``python -m docs.build NAME``):

* a **whole document** (``docs/validation.md``, ``docs/control-rate.md``): the generator makes every line;
* **marked sections** of a hand-written document (the contact-study tables of ``mjcf/README.md``, the
  summary copied into ``README.md``): only the lines between ::

      <!-- generated NAME: `COMMAND`; do not edit by hand -->
      ...
      <!-- end generated NAME -->

  are the generator's; the rest of the file is left alone.

Parts that depend on the machine or the day (wall times, package versions, dates) go between
``<!-- unchecked -->`` and ``<!-- end unchecked -->`` lines: they are written, but ``--check``
ignores them. Everything else must match exactly, so generators round what they print to digits
that a rerun reproduces.

:func:`update_document` and :func:`update_sections` either write (atomically, through a
``.partial`` file and a rename) or check; :class:`DocResult` carries the verdict and a diff summary.
"""

from __future__ import annotations

import difflib
import os
import re
from dataclasses import dataclass
from pathlib import Path

from wmr_mj.errors import ConfigError

__all__ = ["DocResult", "begin_marker", "end_marker", "UNCHECKED_BEGIN", "UNCHECKED_END", "checked_text",
           "provenance_lines", "with_provenance",
           "section_names", "read_section", "replace_sections", "update_document", "update_sections",
           "ensure_writable", "EXIT_CHECK_FAILED", "repo_readme", "update_copies", "section_text"]

#: Exit code of a command whose ``--check`` found a difference.
EXIT_CHECK_FAILED = 1

UNCHECKED_BEGIN = "<!-- unchecked -->"
UNCHECKED_END = "<!-- end unchecked -->"

_BEGIN_RE = re.compile(r"^<!-- generated (?P<name>[A-Za-z0-9_.-]+):.*-->\s*$")
_END_RE = re.compile(r"^<!-- end generated (?P<name>[A-Za-z0-9_.-]+) -->\s*$")


def begin_marker(name: str, command: str) -> str:
    """The line that opens the generated section ``name``, naming the command that regenerates it."""
    return f"<!-- generated {name}: `{command}`; do not edit by hand -->"


def end_marker(name: str) -> str:
    """The line that closes the generated section ``name``."""
    return f"<!-- end generated {name} -->"


@dataclass
class DocResult:
    """Outcome of writing or checking one document.

    Attributes
    ----------
    path : Path
    checked : bool
        ``True`` for ``--check`` (nothing written).
    up_to_date : bool
        The checked parts of the file equal the generator's (always ``True`` after a write).
    diff : str
        Unified diff of the checked parts, committed -> generated (empty when equal), at most
        ``max_diff_lines`` lines.
    changed_lines : int
        Lines removed plus lines added in the full diff.
    """

    path: Path
    checked: bool
    up_to_date: bool
    diff: str = ""
    changed_lines: int = 0

    def summary(self) -> str:
        """One line (and the diff when the check failed)."""
        if not self.checked:
            return f"wrote {self.path}"
        if self.up_to_date:
            return f"{self.path}: up to date"
        return (f"{self.path}: differs from what its generator makes ({self.changed_lines} lines changed); "
                f"regenerate it with the command in its header\n{self.diff}")

    def as_dict(self) -> dict:
        return {"path": str(self.path), "checked": self.checked, "up_to_date": self.up_to_date,
                "changed_lines": self.changed_lines, "diff": self.diff}


def checked_text(text: str) -> str:
    """``text`` without its unchecked blocks (the marker lines stay, so moving a block is a change)."""
    out, skipping = [], False
    for line in text.splitlines():
        s = line.strip()
        if s == UNCHECKED_BEGIN:
            out.append(line)
            skipping = True
        elif s == UNCHECKED_END:
            out.append(line)
            skipping = False
        elif not skipping:
            out.append(line)
    return "\n".join(out) + "\n"


def _spans(lines: list[str], where: str) -> dict[str, tuple[int, int]]:
    """name -> (index of the begin line, index of the end line) of each generated section."""
    spans, open_name, open_at = {}, None, -1
    for i, line in enumerate(lines):
        b, e = _BEGIN_RE.match(line), _END_RE.match(line)
        if b:
            if open_name is not None:
                raise ConfigError(f"{where}: generated section {open_name!r} (line {open_at + 1}) is not closed "
                                  f"before line {i + 1}")
            if b["name"] in spans:
                raise ConfigError(f"{where}: generated section {b['name']!r} appears twice")
            open_name, open_at = b["name"], i
        elif e:
            if e["name"] != open_name:
                raise ConfigError(f"{where}: line {i + 1} closes {e['name']!r}, which is not open")
            spans[open_name] = (open_at, i)
            open_name = None
    if open_name is not None:
        raise ConfigError(f"{where}: generated section {open_name!r} (line {open_at + 1}) is never closed")
    return spans


def section_names(text: str, where: str = "document") -> list[str]:
    """Names of the generated sections of ``text``, in order."""
    return list(_spans(text.splitlines(), where))


def read_section(text: str, name: str, where: str = "document") -> str:
    """The body of the generated section ``name`` (without its marker lines)."""
    lines = text.splitlines()
    spans = _spans(lines, where)
    if name not in spans:
        raise ConfigError(f"{where}: no generated section {name!r} (has: {', '.join(spans) or 'none'})")
    a, b = spans[name]
    return "\n".join(lines[a + 1:b]) + "\n" if b > a + 1 else ""


def replace_sections(text: str, bodies: dict[str, str], command: str, where: str = "document") -> str:
    """``text`` with the body of each named generated section replaced (each must exist)."""
    lines = text.splitlines()
    spans = _spans(lines, where)
    missing = [n for n in bodies if n not in spans]
    if missing:
        raise ConfigError(f"{where}: no generated section {', '.join(map(repr, missing))}; add the marker lines "
                          f"{begin_marker(missing[0], command)!r} and {end_marker(missing[0])!r} where it belongs")
    for name, (a, b) in sorted(spans.items(), key=lambda kv: -kv[1][0]):
        if name in bodies:
            body = bodies[name].rstrip("\n").splitlines()
            lines[a:b + 1] = [begin_marker(name, command), *body, end_marker(name)]
    return "\n".join(lines) + "\n"


def _compare(path: Path, old: str, new: str, max_diff_lines: int) -> DocResult:
    a, b = checked_text(old), checked_text(new)
    if a == b:
        return DocResult(path, True, True)
    diff = list(difflib.unified_diff(a.splitlines(), b.splitlines(), f"{path} (committed)", f"{path} (generated)",
                                     n=1, lineterm=""))
    changed = sum(1 for d in diff[2:] if d[:1] in "+-")
    shown = diff[:max_diff_lines]
    if len(diff) > max_diff_lines:
        shown.append(f"... {len(diff) - max_diff_lines} more diff lines")
    return DocResult(path, True, False, "\n".join(shown), changed)


def ensure_writable(path: Path, what: str = "--out") -> None:
    """Fail at once (``ConfigError``) unless a file can be created beside ``path``: checked before long work."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what}: {path} is a directory, expected a file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"{what}: the folder {parent} does not exist")
    probe = parent / f".{path.name}.probe-{os.getpid()}"
    try:
        with open(probe, "x", encoding="utf-8"):
            pass
        probe.unlink()
    except OSError as e:
        raise ConfigError(f"{what}: cannot write in {parent}: {e.strerror or e}") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise ConfigError(f"{what}: {path} is not writable")


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.partial")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except BaseException:  # a failed or interrupted write leaves the previous document and no partial file
        tmp.unlink(missing_ok=True)
        raise


def _read(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{what}: {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{what}: cannot read {path}: {e}") from None


def provenance_lines(command: str) -> list[str]:
    """The unchecked block that says what made a document: the command, the date, the git revision, and the
    versions of python and every package :data:`wmr_mj.provenance.PACKAGES` names (numpy, scipy, mujoco, numba,
    ...). Unchecked, so a later revision whose generator makes the same document still passes ``--check``."""
    import datetime as _dt

    from wmr_mj.provenance import git_revision, package_versions

    rev = git_revision()
    vers = package_versions()
    return [UNCHECKED_BEGIN,
            f"Made by `{command}` on {_dt.date.today().isoformat()} (git {rev.get('revision', 'unknown')[:10]}"
            + (", dirty" if rev.get("dirty") == "true" else "") + "); "
            + ", ".join(f"{k} {v}" for k, v in vers.items() if v != "not installed")
            + " (the lock: `.ci/lock.txt`).",
            UNCHECKED_END]


def with_provenance(text: str, command: str) -> str:
    """``text`` with its provenance block (:func:`provenance_lines`) after the title line, unless it has one."""
    if f"{UNCHECKED_BEGIN}\nMade by " in text:
        return text
    title, _, rest = text.partition("\n")
    return "\n".join([title, "", *provenance_lines(command), "", rest.lstrip("\n")])


def update_document(path: Path, text: str, check: bool, max_diff_lines: int = 60, what: str = "--out") -> DocResult:
    """Write the whole document ``text`` to ``path``, or (``check``) compare it with the file's checked parts."""
    path = Path(path)
    if check:
        return _compare(path, _read(path, what), text, max_diff_lines)
    _write_atomic(path, text)
    return DocResult(path, False, True)


def update_sections(path: Path, bodies: dict[str, str], command: str, check: bool, max_diff_lines: int = 60,
                    what: str = "document") -> DocResult:
    """Replace the generated sections ``bodies`` of the document at ``path``, or (``check``) compare them."""
    path = Path(path)
    old = _read(path, what)
    new = replace_sections(old, bodies, command, where=str(path))
    if check:
        return _compare(path, old, new, max_diff_lines)
    if new != old:
        _write_atomic(path, new)
    return DocResult(path, False, True)


def section_text(name: str, command: str, body: str) -> str:
    """A generated section with its marker lines, to embed in a whole generated document."""
    return "\n".join([begin_marker(name, command), body.rstrip("\n"), end_marker(name)])


def repo_readme(doc_path: Path) -> Path | None:
    """The ``README.md`` of the source tree holding ``doc_path`` (the nearest folder upwards with a
    ``pyproject.toml``), or ``None``."""
    for d in Path(doc_path).resolve().parents:
        if (d / "pyproject.toml").is_file():
            r = d / "README.md"
            if not r.is_file():
                return None
            try:
                return r.relative_to(Path.cwd().resolve())
            except ValueError:
                return r
    return None


def update_copies(doc_text: str, doc_path: Path, command: str, check: bool) -> list[DocResult]:
    """Copy every generated section of ``doc_text`` that the tree's ``README.md`` also has into it (or check).

    The README states the documents' headline numbers in sections copied verbatim from them, so the
    README's numbers are the documents'; ``tests/project/test_generated_docs.py`` checks the copies without rerunning.
    """
    readme = repo_readme(doc_path)
    if readme is None or readme.resolve() == Path(doc_path).resolve():
        return []
    text = _read(readme, "README")
    shared = [n for n in section_names(doc_text, str(doc_path)) if n in section_names(text, str(readme))]
    if not shared:
        return []
    bodies = {n: read_section(doc_text, n, str(doc_path)) for n in shared}
    return [update_sections(readme, bodies, command, check=check)]
