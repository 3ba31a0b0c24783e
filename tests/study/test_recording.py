"""HDF5 session recording: layout of SYSTEM.md §9, crash safety, resume, clear errors."""
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import h5py
import numpy as np
import pytest

from myotact import __version__
from myotact.config import Config
from myotact.study.recording import SessionFileError, SessionReader, SessionWriter

SRC = str(Path(__file__).resolve().parents[2] / "src")


def trial_data(n, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.001
    sig = {
        "pressure": rng.uniform(0, 5, n),
        "contact_side": rng.integers(0, 3, n).astype(np.int8),
        "object_pos": rng.normal(size=(n, 3)),
        "gaze_on_target": rng.random(n) > 0.2,
        "motor": rng.uniform(-1, 1, n),
    }
    return t, sig


def attrs(i):
    return {"score": 1 / 3, "time_remaining": 0.0, "completed": False, "duration_s": 60.0,
            "trial_seed": 100 + i}


def test_round_trip_layout(tmp_path):
    p = tmp_path / "P01.h5"
    cfg = Config.default().replace(reflex={"k_per_v": 2.5})
    w = SessionWriter(p, "P01", "tactile", 7, cfg, model_xml="<mujoco/>")
    w.write_calibration({"offset_flexor": -0.01, "upper_flexor": 0.4})
    data = {}
    for i in range(3):
        data[i] = trial_data(500 + i, i)
        w.write_trial(i, attrs(i), data[i][1], data[i][0])
    w.close()
    # the §9 layout, read with plain h5py
    with h5py.File(p) as f:
        m = f["meta"].attrs
        assert (m["participant"], m["condition"], m["seed"]) == ("P01", "tactile", 7)
        assert m["software_version"] == __version__ and "created" in m
        assert Config.from_toml(m["config_toml"]) == cfg
        assert f["meta/model_xml"][()].decode() == "<mujoco/>"
        assert f["calibration"].attrs["upper_flexor"] == 0.4
        g = f["trials/002"]
        assert set(g.attrs) >= {"score", "time_remaining", "completed", "duration_s"}
        assert g["t"].shape == (502,) and g["object_pos"].shape == (502, 3)
    r = SessionReader(p)
    assert r.trials() == [0, 1, 2]
    assert r.meta["model_xml"] == "<mujoco/>" and r.calibration["offset_flexor"] == -0.01
    a, arr = r.trial(1)
    assert a["score"] == pytest.approx(1 / 3) and a["trial_seed"] == 101 and a["completed"] == False  # noqa: E712
    np.testing.assert_array_equal(arr["t"], data[1][0])
    for k, v in data[1][1].items():
        np.testing.assert_array_equal(arr[k], v)
        assert arr[k].dtype == v.dtype
    with pytest.raises(KeyError, match="no recorded trial 005"):
        r.trial(5)


def test_killed_writer_loses_nothing_committed(tmp_path):
    p = tmp_path / "P02.h5"
    code = textwrap.dedent(f"""
        import sys, time, numpy as np
        from myotact.study.recording import SessionWriter
        w = SessionWriter({str(p)!r}, "P02", "standard", 3, None)
        for i in range(100):
            n = 2000
            w.write_trial(i, dict(score=0.0, time_remaining=0.0, completed=False,
                                  duration_s=60.0),
                          {{"pressure": np.full(n, float(i))}}, np.arange(n) * 1e-3)
            print(i, flush=True)
            if i == 2:
                time.sleep(60)      # 'simulating' trial 3 when killed
    """)
    env = dict(os.environ, PYTHONPATH=SRC)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, env=env,
                            text=True)
    try:
        lines = [proc.stdout.readline() for _ in range(3)]
        assert [ln.strip() for ln in lines] == ["0", "1", "2"]
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    r = SessionReader(p)
    assert r.trials() == [0, 1, 2]
    assert r.trial(2)[1]["pressure"][0] == 2.0
    # resume continues after the last committed trial
    w = SessionWriter(p, "P02", "standard", 3, None, resume=True)
    assert w.done == [0, 1, 2]
    t, sig = trial_data(100, 3)
    w.write_trial(3, attrs(3), sig, t)
    assert SessionReader(p).trials() == [0, 1, 2, 3]


def test_half_written_trial_is_ignored_and_replaced(tmp_path):
    p = tmp_path / "P03.h5"
    w = SessionWriter(p, "P03", "standard", 1, None)
    t, sig = trial_data(100, 0)
    w.write_trial(0, attrs(0), sig, t)
    with h5py.File(p, "a") as f:                  # what a crash inside write_trial leaves
        g = f["trials"].create_group("001")
        g.create_dataset("t", data=np.arange(5.0))
    assert SessionReader(p).trials() == [0]
    w = SessionWriter(p, "P03", "standard", 1, None, resume=True)
    w.write_trial(1, attrs(1), sig, t)
    assert SessionReader(p).trials() == [0, 1]
    with pytest.raises(SessionFileError, match="already recorded"):
        w.write_trial(1, attrs(1), sig, t)


def test_resume_of_another_session_is_refused(tmp_path):
    p = tmp_path / "P04.h5"
    SessionWriter(p, "P04", "standard", 1, None)
    with pytest.raises(SessionFileError, match="seed"):
        SessionWriter(p, "P04", "standard", 2, None, resume=True)
    with pytest.raises(SessionFileError, match="exists"):
        SessionWriter(p, "P04", "standard", 1, None)


def test_truncated_file_names_the_file(tmp_path):
    p = tmp_path / "P05.h5"
    w = SessionWriter(p, "P05", "tactile", 1, None)
    for i in range(3):
        t, sig = trial_data(3000, i)
        w.write_trial(i, attrs(i), sig, t)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(SessionFileError, match="P05.h5"):
        r = SessionReader(p)
        for i in r.trials():
            r.trial(i)


def test_foreign_files_name_the_file(tmp_path):
    txt = tmp_path / "notes.h5"
    txt.write_text("participant,score\nP01,1\n")
    with pytest.raises(SessionFileError, match="notes.h5.*not a readable HDF5"):
        SessionReader(txt)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(SessionFileError, match="other.h5.*without /meta"):
        SessionReader(other)
    with pytest.raises(SessionFileError, match="no such session file"):
        SessionReader(tmp_path / "absent.h5")


def test_bad_trial_input_is_named(tmp_path):
    w = SessionWriter(tmp_path / "P06.h5", "P06", "standard", 1, None)
    t, sig = trial_data(100, 0)
    with pytest.raises(ValueError, match="signal pressure has shape"):
        w.write_trial(0, attrs(0), {"pressure": np.zeros(99)}, t)
    with pytest.raises(ValueError, match="'pressur' is not a signal"):
        w.write_trial(0, attrs(0), {"pressur": np.zeros(100)}, t)
    with pytest.raises(ValueError, match="attrs lack duration_s"):
        w.write_trial(0, {"score": 0, "time_remaining": 0, "completed": False}, sig, t)
    with pytest.raises(ValueError, match="calibration value"):
        w.write_calibration({"offset_flexor": float("nan")})
    assert SessionReader(tmp_path / "P06.h5").trials() == []


def test_finish_marks_the_session_complete(tmp_path):
    p = tmp_path / "P07.h5"
    w = SessionWriter(p, "P07", "tactile", 0, None, extra_meta={"participant_seed": 12345})
    t, sig = trial_data(50, 0)
    w.write_trial(1, attrs(1), sig, t)
    assert not SessionReader(p).finished
    w.finish(simulated_s=123.5, steps=120000)
    r = SessionReader(p)
    assert r.finished and r.meta["simulated_s"] == 123.5 and r.meta["participant_seed"] == 12345
    with pytest.raises(SessionFileError, match="closed"):
        w.write_trial(2, attrs(2), sig, t)


def test_writer_waits_for_a_reader_holding_the_file(tmp_path):
    """Another process holding the file open (polling progress) must not make the writer fail:
    HDF5's file lock is waited for."""
    p = tmp_path / "P08.h5"
    w = SessionWriter(p, "P08", "standard", 0, None)
    t, sig = trial_data(50, 0)
    code = f"import h5py, time, sys\nf = h5py.File({str(p)!r}, 'r')\nprint('open', flush=True)\n" \
           "time.sleep(1.0)\nf.close()\n"
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "open"
        w.write_trial(1, attrs(1), sig, t)        # waits for the lock, then writes
    finally:
        proc.wait(10)
    assert SessionReader(p).trials() == [1]
