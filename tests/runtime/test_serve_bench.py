"""The whole real-time loop without hardware: ``myotact serve-bench`` ↔ ``myotact run`` over LSL,
and ``myotact calibrate`` with the bench's scripted participant."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import finish
from myotact.config import Config
from myotact.pipelines.serve import GraspScript, scripted_calibration

#: LSL processes: outside the fast loop (-m "not slow and not integration")
pytestmark = pytest.mark.integration


def test_serve_bench_and_run_grasp_and_lift_the_cylinder(make_config, tmp_path, spawn):
    base, _ = make_config()
    cfg, cfg_path = make_config(calibration=scripted_calibration(base),
                                runtime={"auto_trial": True})
    from myotact.bench import nominal_geometry
    script_s = GraspScript(nominal_geometry()).duration_s
    truth, rec = tmp_path / "truth.npz", tmp_path / "run.h5"
    run = spawn("-m", "myotact", "run", "--config", str(cfg_path), "--duration",
                f"{script_s + 4.0:.1f}", "--record", str(rec))
    bench = spawn("-m", "myotact", "serve-bench", "--config", str(cfg_path), "--duration",
                  f"{script_s + 0.5:.1f}", "--truth", str(truth))
    finish(bench, 90)
    finish(run, 90)
    tr = np.load(truth)
    z0 = float(tr["object_start_pos"][2])
    lift = tr["object_pos"][-1, 2] - z0
    # the script lifts the wrist by 8 cm; the object comes with it when the grasp holds
    assert lift > 0.05, f"object lifted by {lift * 1e3:.1f} mm only"
    assert tr["motor"].max() > 0.3                   # the runtime's closing command arrived
    from myotact.study.recording import SessionReader
    attrs, sig = SessionReader(rec).trial(0)
    assert sig["u_close"].max() > 0.3
    assert sig["pressure"].max() >= cfg.reflex.p_grasp_v    # a real grasp on the thumb sensor
    assert np.all(np.isfinite(sig["env_flexor"]))
    assert attrs["timing_ticks"] == sig["t"].size


def test_calibrate_with_the_scripted_participant_writes_the_calibration(make_config, tmp_path,
                                                                        spawn):
    cfg, cfg_path = make_config(calibration={"window_s": 0.8},
                                runtime={"calibration_pause_s": 0.3})
    out = tmp_path / "calibrated.toml"
    bench = spawn("-m", "myotact", "serve-bench", "--config", str(cfg_path), "--script",
                  "calibration", "--duration", "8")
    cal = spawn("-m", "myotact", "calibrate", "--config", str(cfg_path), "-o", str(out),
                "--yes")
    _, err = finish(cal, 90)
    bench.send_signal(2)
    assert "FLEXION" in err and "EXTENSION" in err and "REST" in err
    new = Config.load(out)
    assert new.lsl == cfg.lsl                              # the rest of the config is kept
    c = new.calibration
    # the scripted participant's calibration (5 s windows, offline): same person, same procedure
    ref = scripted_calibration(cfg)
    for ch in ("flexor", "extensor"):
        assert getattr(c, f"upper_{ch}") > getattr(c, f"lower_{ch}") > 0
        np.testing.assert_allclose(getattr(c, f"upper_{ch}"), ref[f"upper_{ch}"], rtol=0.3)
        assert getattr(c, f"offset_{ch}") < 0


def test_calibrate_refuses_an_impossible_calibration_naming_the_channel(make_config, tmp_path,
                                                                        spawn):
    cfg, cfg_path = make_config(calibration={"window_s": 0.8, "settle_s": 0.2},
                                runtime={"calibration_pause_s": 0.2})
    # nobody contracts: the flexion "MVC" is rest, so no upper threshold is above its lower one
    n = 6000
    rng = np.random.default_rng(3)
    np.savez(tmp_path / "rest.npz", emg=0.003 * rng.standard_normal((n, 2)),
             pressure=np.zeros(n), contact=np.zeros(n))
    src = spawn("-m", "myotact.runtime.loopback", "--config", str(cfg_path), "--signals",
                str(tmp_path / "rest.npz"), "--out", str(tmp_path / "o.npz"), "--lead-s", "0")
    cal = spawn("-m", "myotact", "calibrate", "--config", str(cfg_path), "-o",
                str(tmp_path / "c.toml"), "--yes")
    _, err = cal.communicate(timeout=90)
    assert cal.returncode != 0
    assert "calibration refused" in err and ("flexor" in err or "extensor" in err)
    assert not (tmp_path / "c.toml").exists()
    src.send_signal(2)


@pytest.mark.slow
def test_a_simulated_participant_closes_the_hand_on_the_cylinder_over_lsl(make_config, tmp_path,
                                                                          spawn):
    from myotact.pipelines.serve import participant_calibration

    base, _ = make_config()
    cfg, cfg_path = make_config(calibration=participant_calibration(base, condition="tactile"),
                                runtime={"auto_trial": True})
    truth, rec = tmp_path / "truth.npz", tmp_path / "run.h5"
    # 28 s of the bench: the participant explores by touch before closing (this one, the
    # frozen model of issue 19, taps for ≈ 13 s and closes at ≈ 19 s in the same trial offline)
    run = spawn("-m", "myotact", "run", "--config", str(cfg_path), "--condition", "tactile",
                "--duration", "31", "--record", str(rec))
    bench = spawn("-m", "myotact", "serve-bench", "--config", str(cfg_path), "--script",
                  "participant", "--condition", "tactile", "--duration", "28", "--truth",
                  str(truth))
    finish(bench, 90)
    finish(run, 90)
    tr = np.load(truth)
    # the participant reached, closed the hand through its sEMG and the runtime, and squeezed the
    # cylinder: the thumb sensor reached the grasp threshold (the bench's physics, not a script)
    assert tr["motor"].max() > 0.1
    assert tr["pressure"].max() >= cfg.reflex.p_grasp_v
    from myotact.study.recording import SessionReader
    _, sig = SessionReader(rec).trial(0)
    assert sig["tactor_amp"].max() > 0          # the tactile condition's feedback was streamed
