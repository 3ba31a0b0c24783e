"""Import of LabRecorder XDF sessions: a file written here in the XDF 1.0 format (xdfwrite.py),
read with pyxdf, into a session recording and the same metrics."""
import math

import numpy as np
import pytest

from myotact.config import Config
from myotact.study.metrics import session_metrics
from myotact.study.recording import SessionReader
from myotact.study.xdf import XdfImportError, import_xdf, xdf_trials

from .xdfwrite import write_xdf

CFG = Config.default()
T0 = 1000.0                      # LSL clock at the start of the recording
P_HI = CFG.reflex.p_grasp_v + 0.8


def contact_volts(s):
    c = CFG.contact
    return c.v_lo + s * (c.v_hi - c.v_lo)


def session_streams(with_gaze=True):
    ts = T0 + np.arange(0, 21.0, 0.001)
    rel = ts - T0
    pressure = np.zeros(ts.size)
    contact = np.zeros(ts.size)
    # trial 1 (0.5 .. 10.5 s): two exploring touches (palmar 2 s, dorsal 3 s), grasp at 5 s
    contact[(rel >= 2.0) & (rel < 2.3)] = contact_volts(0.3)
    contact[(rel >= 3.0) & (rel < 3.2)] = contact_volts(0.8)
    contact[(rel >= 4.5) & (rel < 9.0)] = contact_volts(0.4)
    pressure[(rel >= 5.0) & (rel < 9.0)] = P_HI
    # trial 2 (12 .. 20 s): one touch at 12.5 s, grasp at 13.0 s, released at 17.0 s
    contact[(rel >= 12.5) & (rel < 12.6)] = contact_volts(0.9)
    contact[(rel >= 12.9) & (rel < 17.0)] = contact_volts(0.4)
    pressure[(rel >= 13.0) & (rel < 17.0)] = P_HI
    motor = np.zeros((ts.size, 3))
    opening = (rel >= 16.9) & (rel < 17.3)           # trial 2: the voluntary opening releases
    motor[opening, 1], motor[opening, 2] = 0.5, -0.5
    # gaze at 50 Hz: away 0.5 .. 3.0 s (25 % of trial 1) and never in trial 2
    tg = T0 + np.arange(0, 21.0, 0.02)
    gaze = ((tg - T0 < 0.5) | (tg - T0 >= 3.0)).astype(float)
    # motion capture at 100 Hz: trial 2 picks the object out of the start bin and places it
    tm = T0 + np.arange(0, 21.0, 0.01)
    r = tm - T0
    wp = np.array([(0, 0, 0, .06), (13.5, 0, 0, .06), (14.5, 0, 0, .15), (15.5, .175, 0, .15),
                   (16.5, .175, 0, .06), (21, .175, 0, .06)])
    pos = np.column_stack([np.interp(r, wp[:, 0], wp[:, i]) for i in (1, 2, 3)])
    markers = [(T0 + 0.5, "trial_start 1"), (T0 + 6.0, "slip fast"),
               (T0 + 10.5, "trial_end 1 score=0.667 success=0"),
               (T0 + 12.0, "Trial start 2"), (T0 + 20.0, "trial end 2")]
    streams = [
        dict(name="myotact.pressure", type="Pressure", srate=1000, fmt="float32",
             stamps=ts, values=pressure),
        dict(name="myotact.contact", type="Contact", srate=1000, fmt="float32",
             stamps=ts, values=contact),
        dict(name="myotact.motor", type="Motor", srate=1000, fmt="double64",
             stamps=ts, values=motor),
        dict(name="OptiTrack cylinder", type="Mocap", srate=100, fmt="double64",
             stamps=tm, values=pos),
        dict(name="myotact.markers", type="Markers", srate=0, fmt="string",
             stamps=[m[0] for m in markers], values=[m[1] for m in markers]),
    ]
    if with_gaze:
        streams.append(dict(name="Tobii AOI", type="Gaze", srate=50, fmt="float32",
                            stamps=tg, values=gaze))
    return streams


def test_xdf_session_imports_into_the_same_metrics(tmp_path):
    xdf = tmp_path / "sub-01.xdf"
    write_xdf(xdf, session_streams())
    h5 = import_xdf(xdf, tmp_path / "S01.h5", "S01", "tactile", CFG)
    r = SessionReader(h5)
    assert r.trials() == [1, 2] and r.failed_sensors == set()
    a1, s1 = r.trial(1)
    assert a1["score"] == pytest.approx(0.667) and not a1["completed"]
    assert s1["t"].size == 10000 and s1["t"][0] == 0.0
    a2, s2 = r.trial(2)
    # scored from motion capture: released at 17 s, the object rests from 16.5 s → 17.0 + settle
    assert a2["score"] == 1.0 and a2["completed"] and a2["duration_s"] == pytest.approx(8.0)
    assert a2["time_remaining"] == pytest.approx(52.0)
    assert s2["object_pos"].shape == (8000, 3)
    rows = session_metrics(r, CFG, failed={"pressure"} if not _have_slips() else ())
    m1, m2 = rows
    assert m1["look_away"] == pytest.approx(0.25, abs=0.003)        # 2.5 s of 10 s, 50 Hz gaze
    assert m2["look_away"] == 0.0
    # contacts before the grasp (pressure ≥ p_g at 5 s): 3 onsets, incl. the grasping contact at
    # 4.5 s, ÷ 60 s (failed); trial 2: 2 onsets before 13 s ÷ 8 s. Without the pressure (the
    # fallback grasp = the palmar contact from 4.5 s / 12.9 s) one fewer in each.
    k = 0 if _have_slips() else 1
    assert m1["exploration_rate"] == pytest.approx((3 - k) / 60.0)
    assert m2["exploration_rate"] == pytest.approx((2 - k) / 8.0)
    if _have_slips():
        assert m1["fast_slip_rate"] == pytest.approx(1 / 60.0)      # the drop at 9 s
        assert m2["fast_slip_rate"] == 0.0                           # released: no slip


def _have_slips():
    try:
        from myotact.control import detect_slips  # noqa: F401
        return True
    except ImportError:
        return False


def test_missing_stream_is_a_failed_sensor(tmp_path):
    xdf = tmp_path / "sub-02.xdf"
    write_xdf(xdf, session_streams(with_gaze=False))
    h5 = import_xdf(xdf, tmp_path / "S02.h5", "S02", "standard", CFG)
    r = SessionReader(h5)
    assert r.failed_sensors == {"gaze"}
    rows = session_metrics(r, CFG, failed={"pressure"})
    assert all(math.isnan(m["look_away"]) for m in rows)
    assert all(math.isnan(m["fast_slip_rate"]) for m in rows)


def test_streams_are_mapped_by_configured_name(tmp_path):
    xdf = tmp_path / "sub-03.xdf"
    streams = session_streams()
    for s in streams:
        if s["type"] == "Pressure":
            s["name"], s["type"] = "FSR thumb", "Force"     # neither default name nor type
    write_xdf(xdf, streams)
    _, failed = xdf_trials(xdf, CFG)
    assert "pressure" in failed
    _, failed = xdf_trials(xdf, CFG.replace(study={"xdf_pressure": "FSR thumb"}))
    assert "pressure" not in failed


def test_bad_xdf_files_are_named(tmp_path):
    foreign = tmp_path / "x.xdf"
    foreign.write_bytes(b"RIFF....WAVEfmt ")
    with pytest.raises(XdfImportError, match="x.xdf: not a readable XDF"):
        xdf_trials(foreign, CFG)
    nomark = tmp_path / "nomark.xdf"
    write_xdf(nomark, [s for s in session_streams() if s["type"] != "Markers"])
    with pytest.raises(XdfImportError, match="nomark.xdf: no marker stream"):
        xdf_trials(nomark, CFG)
    unended = tmp_path / "unended.xdf"
    streams = session_streams()
    mk = next(s for s in streams if s["type"] == "Markers")
    mk["values"][2] = "note"                                  # trial 1 never ended
    write_xdf(unended, streams)
    with pytest.raises(XdfImportError, match="trial 1 was not ended"):
        xdf_trials(unended, CFG)
