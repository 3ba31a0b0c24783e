"""Per-trial and per-participant metrics (definitions in docs/study.md / metrics.py docstring)."""
import math

import numpy as np
import pandas as pd
import pytest

from myotact.config import Config
from myotact.study.metrics import (PARTICIPANTS_COLUMNS, TRIALS_COLUMNS, contact_onsets,
                                   grasp_index, parse_failed_sensors, participant_means,
                                   study_tables, trial_metrics, write_tables)
from myotact.study.recording import SessionWriter

try:
    from myotact.control import detect_slips  # noqa: F401
    HAVE_SLIPS = True
except ImportError:
    HAVE_SLIPS = False
needs_control = pytest.mark.skipif(not HAVE_SLIPS, reason="myotact.control.detect_slips missing")

CFG = Config.default()
PG = CFG.reflex.p_grasp_v


def constructed_trial(n=10000, seed=0):
    """10 s: three contacts (one chattering), grasp at 6 s, gaze away 25 % of the time."""
    t = np.arange(n) * 0.001
    side = np.zeros(n, np.int8)
    side[1000:1400] = 1                     # palmar contact
    side[2000:2300] = 2                     # dorsal contact ...
    side[2300:2310] = 1                     # ... sliding onto palmar: same contact
    side[2310:2315] = 0                     # 5 ms dropout (chatter): same contact
    side[2315:2600] = 1
    side[3000:3100] = 2                     # a third contact
    side[5500:] = 1                         # the grasping contact
    pressure = np.zeros(n)
    pressure[6000:] = PG + 0.5              # grasp onset at tick 6000
    side[7000:7050] = 0                     # lost and regained after the grasp: not counted
    gaze = np.ones(n, bool)
    gaze[:2500] = False
    return t, {"contact_side": side, "pressure": pressure, "gaze_on_target": gaze,
               "u_open": np.zeros(n)}


def test_contact_onsets_debounce_and_side_change():
    t, a = constructed_trial()
    on = contact_onsets(a["contact_side"], debounce_ticks=20)
    assert on.tolist() == [1000, 2000, 3000, 5500, 7050]
    # without debounce the 5 ms dropout is a fourth onset
    assert 2315 in contact_onsets(a["contact_side"], debounce_ticks=0).tolist()
    # a contact already present at tick 0 is not an onset
    assert contact_onsets(np.array([1, 1, 0, 0, 1]), 1).tolist() == [4]


def test_grasp_from_pressure_and_fallback():
    t, a = constructed_trial()
    assert grasp_index(a["pressure"], PG) == 6000
    assert grasp_index(np.zeros(10), PG) is None
    # pressure failed: the first palmar contact that lasts 1 s (the one from 5.5 s)
    assert grasp_index(None, PG, contact_side=a["contact_side"], fallback_ticks=1000) == 5500


@needs_control
def test_a_pressure_spike_is_not_the_grasp():
    """The thumb pad's spike when the closing fingers strike the object (5 ms ≥ p_g at 2.5 s)
    does not end the exploration count: the grasp is the first run held [study] grasp_hold_s."""
    t, a = constructed_trial()
    a["pressure"][2500:2505] = PG + 1.0
    assert grasp_index(a["pressure"], PG) == 2500
    assert grasp_index(a["pressure"], PG, hold_ticks=1000) == 6000
    held = trial_metrics(attrs(True, 10.0), {**a, "t": t}, CFG)
    first = trial_metrics(attrs(True, 10.0), {**a, "t": t},
                          CFG.replace(study={"grasp_hold_s": 0.0}))
    assert held["exploration_rate"] == pytest.approx(4 / 10.0)   # 1.0, 2.0, 3.0, 5.5 s
    assert first["exploration_rate"] == pytest.approx(2 / 10.0)  # only those before 2.5 s


def attrs(completed, duration, score=1.0, tr=None):
    return {"score": score, "time_remaining": (60 - duration) if completed else 0.0,
            "completed": completed, "duration_s": duration}


@needs_control
def test_trial_metrics_of_a_constructed_success():
    t, a = constructed_trial()
    m = trial_metrics(attrs(True, 10.0), {"t": t, **a}, CFG)
    assert m["look_away"] == pytest.approx(0.25)
    assert m["exploration_rate"] == pytest.approx(4 / 10.0)       # 4 onsets before 6 s, ÷ 10 s
    assert m["fast_slip_rate"] == 0.0                              # pressure never falls
    assert m["score"] == 1.0 and m["time_remaining"] == 50.0


def test_unsuccessful_trial_time_is_the_limit():
    t, a = constructed_trial()
    # (pressure marked failed, so the grasp is the fallback one at 5.5 s: 3 onsets before it)
    m = trial_metrics(attrs(False, 60.0, score=2 / 3), {"t": t, **a}, CFG, failed={"pressure"})
    assert m["exploration_rate"] == pytest.approx(3 / 60.0)
    cfg30 = CFG.replace(study={"limit_s": 30.0})
    m = trial_metrics(attrs(False, 30.0), {"t": t, **a}, cfg30, failed={"pressure"})
    assert m["exploration_rate"] == pytest.approx(3 / 30.0)


def test_failed_sensors_give_missing_never_zero():
    t, a = constructed_trial()
    arr = {"t": t, **a}
    m = trial_metrics(attrs(True, 10.0), arr, CFG, failed={"pressure", "gaze"})
    assert math.isnan(m["fast_slip_rate"]) and math.isnan(m["look_away"])
    # exploration still computed, grasp from the palmar-contact fallback (5.5 s): 3 onsets
    assert m["exploration_rate"] == pytest.approx(3 / 10.0)
    m = trial_metrics(attrs(True, 10.0), arr, CFG, failed={"contact", "pressure"})
    assert math.isnan(m["exploration_rate"])
    # a signal absent from the recording counts as failed
    m = trial_metrics(attrs(True, 10.0), {"t": t, "contact_side": a["contact_side"]}, CFG)
    assert math.isnan(m["look_away"]) and math.isnan(m["fast_slip_rate"])


def test_parse_failed_sensors():
    assert parse_failed_sensors("P03:pressure P11:gaze,P03:contact") == {
        "P03": frozenset({"pressure", "contact"}), "P11": frozenset({"gaze"})}
    assert parse_failed_sensors("") == {}
    with pytest.raises(ValueError, match="'P03:eyes'"):
        parse_failed_sensors("P03:eyes")


def test_participant_means_skip_missing_and_keep_all_missing_empty(tmp_path):
    rows = []
    for p, cond, vals in (("P01", "standard", [0.0, 1 / 3, 1.0]),
                          ("P02", "tactile", [1.0, 1.0, 2 / 3])):
        for i, v in enumerate(vals, start=1):
            rows.append(dict(participant=p, condition=cond, trial=i, score=v,
                             time_remaining=10.0 * i, look_away=0.1 * i if p == "P01" else np.nan,
                             exploration_rate=np.nan if (p, i) == ("P02", 2) else 0.5,
                             fast_slip_rate=0.0, completed=v == 1.0, duration_s=60.0))
    trials = pd.DataFrame(rows, columns=list(TRIALS_COLUMNS))
    parts = participant_means(trials)
    assert list(parts.columns) == list(PARTICIPANTS_COLUMNS)
    p1, p2 = parts.iloc[0], parts.iloc[1]
    assert p1.score == pytest.approx(4 / 9) and p1.look_away == pytest.approx(0.2)
    assert math.isnan(p2.look_away) and p2.exploration_rate == 0.5 and p2.fast_slip_rate == 0.0
    write_tables(tmp_path, trials, parts)
    text = (tmp_path / "participants.csv").read_text().splitlines()
    assert text[0] == ",".join(PARTICIPANTS_COLUMNS)
    assert text[2].split(",")[4] == ""                      # P02 look_away: empty cell
    assert (tmp_path / "trials.csv").read_text().splitlines()[0] == ",".join(TRIALS_COLUMNS)
    back = pd.read_csv(tmp_path / "participants.csv")
    assert back.look_away.isna().tolist() == [False, True]
    bad = trials.copy()
    bad.loc[0, "condition"] = "tactile"
    with pytest.raises(ValueError, match="P01 appear in more than one condition"):
        participant_means(bad)


def test_study_tables_from_sessions_with_recorded_failure(tmp_path):
    t, a = constructed_trial()
    paths = []
    for p, cond, failed in (("P01", "standard", ("pressure", "gaze")), ("P02", "tactile", ())):
        w = SessionWriter(tmp_path / f"{p}.h5", p, cond, 1, CFG, failed_sensors=failed)
        for i in (1, 2):
            w.write_trial(i, attrs(True, 10.0), a, t)
        paths.append(w.path)
    if not HAVE_SLIPS:
        trials, parts = study_tables(paths, failed={"P02": ("pressure",)})
    else:
        trials, parts = study_tables(paths)
    assert trials.trial.tolist() == [1, 2, 1, 2]
    assert trials[trials.participant == "P01"].look_away.isna().all()
    assert trials[trials.participant == "P01"].fast_slip_rate.isna().all()
    assert parts.set_index("participant").loc["P02", "look_away"] == pytest.approx(0.25)
