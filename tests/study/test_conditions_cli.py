"""Issue 19 item 3, from the command line: ``myotact study --conditions
standard,tactile,feedback,reflexes`` runs the four conditions of SYSTEM.md §3.7 in balanced
groups, writes the paper's statistics (standard vs tactile) and one comparison with standard per
ablation, and the report compares every condition with standard."""
import json
import subprocess
import sys

import pandas as pd
import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]

SHORT = ("[study]\nlimit_s = 4.0\npractice_vision_successes = 0\npractice_vision_max_s = 0.0\n"
         "practice_blind_s = 0.0\n\n[calibration]\nwindow_s = 2.0\n")


def test_four_conditions_from_the_command_line(tmp_path):
    cfg = tmp_path / "short.toml"
    cfg.write_text(SHORT)
    out = tmp_path / "four"
    done = subprocess.run(
        [sys.executable, "-m", "myotact", "study", "--out", str(out), "--participants", "8",
         "--trials", "1", "--seed", "4", "--conditions", "standard,tactile,feedback,reflexes",
         "--config", str(cfg), "--workers", "1", "--quiet"],
        capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr[-2000:]
    parts = pd.read_csv(out / "participants.csv")
    assert parts.condition.value_counts().to_dict() == {
        "standard": 2, "tactile": 2, "feedback": 2, "reflexes": 2}
    assert len(pd.read_csv(out / "trials.csv")) == 8
    for name in ("stats.json", "stats-feedback.json", "stats-reflexes.json"):
        assert json.loads((out / name).read_text()), name
    html = (out / "report.html").read_text()
    sec = html[html.index("Every condition against standard</h2>"):]
    sec = sec[:sec.index("</table>")]
    for cond in ("tactile", "feedback", "reflexes"):
        assert f">{cond}<" in sec, cond
