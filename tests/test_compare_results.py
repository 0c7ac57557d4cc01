"""scripts/compare_results.py, the guard that a change keeps the report's verdicts and numbers: it must object to a
moved number or verdict and let timings and paths pass."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "compare_results.py"

BASE = {
    "summary": {"confirmed": 18, "refuted": 16},
    "claims": [{"id": "sim.a", "verdict": "confirmed", "margin": 0.25}, {"id": "stab.b", "verdict": "refuted"}],
    "sections": {"simulation": {"wall_time_s": 3.0, "figure": "a.png", "rms": 0.01}},
    "generator": {"generated_utc": "2026-01-01"},
}


def _run(tmp_path: Path, new: dict) -> subprocess.CompletedProcess[str]:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(BASE), encoding="utf-8")
    b.write_text(json.dumps(new), encoding="utf-8")
    return subprocess.run([sys.executable, str(SCRIPT), str(a), str(b)], capture_output=True, text=True, check=False)


def test_timings_and_dates_may_move(tmp_path: Path) -> None:
    new = json.loads(json.dumps(BASE))
    new["sections"]["simulation"]["wall_time_s"] = 9.0
    new["generator"]["generated_utc"] = "2026-12-25"
    out = _run(tmp_path, new)
    assert out.returncode == 0, out.stdout
    assert "0 differ" in out.stdout


def test_a_moved_margin_or_verdict_is_reported_by_its_claim(tmp_path: Path) -> None:
    new = json.loads(json.dumps(BASE))
    new["claims"][0]["margin"] = 0.26
    new["claims"][1]["verdict"] = "confirmed"
    out = _run(tmp_path, new)
    assert out.returncode == 1
    assert "claims[sim.a].margin: 0.25 -> 0.26" in out.stdout
    assert "claims[stab.b].verdict: 'refuted' -> 'confirmed'" in out.stdout


def test_an_added_key_is_listed_but_is_not_a_moved_value(tmp_path: Path) -> None:
    new = json.loads(json.dumps(BASE))
    new["robot"] = {"name": "scorbot_er"}
    out = _run(tmp_path, new)
    assert out.returncode == 0 and "added    robot.name: 'scorbot_er'" in out.stdout
