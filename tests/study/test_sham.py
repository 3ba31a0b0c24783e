"""SYSTEM.md §5 and §10, from outside (the command line): with ``[feedback] amplitude_a = 0`` a
``feedback`` study is bit-identical to a ``standard`` study of the same seed, trial by trial (a
tactor that never vibrates teaches nothing), and with the tactor on it is not."""
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from myotact.study.recording import SessionReader

pytestmark = [pytest.mark.integration, pytest.mark.slow]

#: short trials, one practice phase cut short: the hand reaches, touches and closes on the
#: object within the trials (the tactor would vibrate)
SHORT = {"limit_s": 14.0, "practice_vision_successes": 1, "practice_vision_max_s": 12.0,
         "practice_blind_s": 0.0}
#: what the participant's actions and the physics give, tick by tick
TRACES = ("emg_flexor", "emg_extensor", "s_flexor", "s_extensor", "u_close", "u_open", "motor",
          "pressure", "contact_raw", "contact_side", "object_pos", "object_quat", "aperture",
          "gaze_on_target")


def _studies(tmp_path, runs):
    """``myotact study`` from the command line, one fresh process (with its own Dask worker)
    per ``(name, condition, amplitude)``, all started at once; their folders by name."""
    procs = {}
    for name, condition, amplitude in runs:
        cfg = tmp_path / f"{name}.toml"
        short = "\n".join(f"{k} = {v}" for k, v in SHORT.items())
        cfg.write_text(f"[study]\n{short}\n\n[calibration]\nwindow_s = 2.0\n\n"
                       f"[feedback]\namplitude_a = {amplitude}\n")
        procs[name] = subprocess.Popen(
            [sys.executable, "-m", "myotact", "study", "--out", str(tmp_path / name),
             "--participants", "2", "--trials", "2", "--seed", "2", "--conditions", condition,
             "--config", str(cfg), "--workers", "1", "--quiet", "--no-report"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    for name, proc in procs.items():
        _, err = proc.communicate(timeout=900)
        assert proc.returncode == 0, err[-2000:]
    return {name: tmp_path / name for name in procs}


def _traces(out):
    res = {}
    for path in sorted((out / "sessions").glob("*.h5")):
        r = SessionReader(path)
        for i in r.trials():
            attrs, arr = r.trial(i)
            res[(path.stem, i)] = (attrs["score"], {k: np.asarray(arr[k]) for k in TRACES})
    return res


def _trials(out):
    return pd.read_csv(out / "trials.csv").drop(columns="condition")


def test_a_silent_feedback_study_is_the_standard_study(tmp_path):
    out = _studies(tmp_path, [("standard", "standard", 0.5), ("sham", "feedback", 0.0),
                              ("feedback", "feedback", 0.5)])
    std, sham = out["standard"], out["sham"]
    pd.testing.assert_frame_equal(_trials(std), _trials(sham))
    a, b = _traces(std), _traces(sham)
    assert a.keys() == b.keys() and len(a) == 4
    for key in a:
        assert a[key][0] == b[key][0]
        for name in TRACES:
            np.testing.assert_array_equal(a[key][1][name], b[key][1][name], err_msg=f"{key} {name}")
    # the test can fail: with the tactor on, the same people do something else
    on = _traces(out["feedback"])
    contact = sum(int((a[k][1]["contact_side"] != 0).any()) for k in a)
    assert contact >= 2, "no trial touched the object: the identity would be trivial"
    # (in 14 s the felt touches change the taps — where the hand stops — more often than the
    # closing command)
    assert any(not np.array_equal(a[k][1][name], on[k][1][name]) for k in a
               for name in ("motor", "contact_side", "object_pos"))
