"""``docs/results-reference.md`` is what the typed result records give (``python docs/results_reference.py
--check``), lists every metric, campaign column and league field with its unit, and a stale file fails the check."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("results_reference", REPO / "docs" / "results_reference.py")
reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference)


def test_the_committed_reference_passes_its_check():
    r = subprocess.run([sys.executable, str(REPO / "docs" / "results_reference.py"), "--check"], capture_output=True,
                       text=True, timeout=120, cwd=REPO)
    assert r.returncode == 0, r.stderr


def test_the_reference_has_a_row_with_the_unit_of_every_field():
    """22 metrics, 3 + 14 fixed campaign columns, 10 league fields and 6 league table columns: 55 rows."""
    text = reference.render()
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == 55
    for row in ("| `max_dist_m` | m |", "| `electrical_energy_j` | J |", "| `max_abs_wheel_rate_rad_s` | rad/s |",
                "| `iae_cross_track_m_s` | m s |", "| `completed` | - |", "| `zoh_spectral_radius` | 1 |",
                "| `path_t_s` | s |", "| `stop_reason` | - |", "| `certified` | - |"):
        assert row in text, row
    assert r"largest \|x error\|" in text  # a bar inside a cell is escaped


def test_a_stale_reference_fails_the_check(tmp_path, monkeypatch, capsys):
    stale = tmp_path / "results-reference.md"
    stale.write_text(reference.render().replace("| m |", "| mm |", 1), encoding="utf-8")
    monkeypatch.setattr(reference, "DOC", stale)
    assert reference.main(["--check"]) == 1 and "out of date" in capsys.readouterr().err
    assert reference.main([]) == 0 and reference.main(["--check"]) == 0
    assert stale.read_text(encoding="utf-8") == reference.render()
