"""The closed loop of one trial on the real bench and controller (myotact.study.trial)."""
import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from myotact.bench import Bench
from myotact.config import Condition, Config
from myotact.control import Controller
from myotact.participants import Participant, Population
from myotact.study.trial import RECORDED_SIGNALS, calibrate_participant, run_trial

#: a participant who remembers the layout exactly (no reach, orientation or placement error)
SKILLED = dict(bias_along_m=0.0, bias_lateral_m=0.0, sd_along_frac=0.0, sd_lateral_deg=0.0,
               sd_height_m=0.0, sd_yaw_deg=0.0, place_sd_m=0.0)


def make(condition, seed=0, **policy):
    par = Population().draw("T01", condition, np.random.default_rng(seed))
    return Participant(dataclasses.replace(par, policy=dataclasses.replace(par.policy, **policy)))


def run(p, condition=None, seed=0, limit_s=30.0, rng_seed=1):
    cfg = Config.default()
    cal = calibrate_participant(p, cfg)
    cfg = cfg.replace(calibration=cal.as_config_section())
    bench = Bench(cfg, seed=seed)
    ctrl = Controller(cfg, condition or p.condition)
    return run_trial(p, bench, ctrl, limit_s=limit_s, rng=np.random.default_rng(rng_seed))


def test_same_seed_same_trial_and_every_signal_recorded():
    a = run(make("tactile", 3), seed=3, limit_s=6.0)
    b = run(make("tactile", 3), seed=3, limit_s=6.0)
    assert a.steps == b.steps == 6000
    assert set(RECORDED_SIGNALS) <= set(a.signals)
    for name in RECORDED_SIGNALS:
        assert a.signals[name].shape[0] == a.t.size
        np.testing.assert_array_equal(a.signals[name], b.signals[name], err_msg=name)
    c = run(make("tactile", 3), seed=3, limit_s=6.0, rng_seed=2)
    assert not np.array_equal(a.signals["emg_flexor"], c.signals["emg_flexor"]) or \
        not np.array_equal(a.signals["gaze_on_target"], c.signals["gaze_on_target"])


def test_skilled_participant_completes_a_tactile_trial():
    results = [run(make("tactile", s, **SKILLED), seed=s, limit_s=60.0) for s in (2, 0)]
    done = [r for r in results if r.success]
    assert done, [(r.score, r.attempts) for r in results]
    r = done[0]
    assert r.score == 1.0 and r.time_remaining > 0
    assert r.duration_s == pytest.approx(r.steps / 1000)
    # the trial ended on the scorer's success: the object rests in the end bin
    assert r.signals["object_pos"][-1][0] > 0.05


@pytest.mark.slow
def test_without_feedback_the_same_participant_explores_longer():
    """A reach that lands the fingers beside the object (3 cm lateral bias): with the tactor the
    back-of-finger contact says where the object is; without it the search is blind."""
    explore = {"tactile": 0.0, "standard": 0.0}
    for s in range(3):
        for cond in explore:
            r = run(make(cond, s, **dict(SKILLED, bias_lateral_m=-0.03)), seed=s, limit_s=40.0)
            explore[cond] += r.extra["exploration_s"]
    assert explore["standard"] > explore["tactile"], explore


@pytest.mark.slow
def test_reflexes_change_outcomes_where_needed():
    reflex_only = Condition("reflex-only", feedback=False, reflexes=True)
    # over-grasp: a participant who squeezes at full command for 2 s after the stall
    for s in range(2):
        hard = make("standard", s, **dict(SKILLED, close_s=1.0, close_hold_s=2.0))
        with_r = run(hard, condition=reflex_only, seed=s, limit_s=12.0)
        hard = make("standard", s, **dict(SKILLED, close_s=1.0, close_hold_s=2.0))
        without = run(hard, condition="standard", seed=s, limit_s=12.0)
        assert with_r.signals["pressure"].max() < without.signals["pressure"].max() - 0.1
    # anti-slip: a light grasp and a fast transport
    scores = {"reflex": 0.0, "none": 0.0}
    for s in range(3):
        weak = dict(SKILLED, close_s=0.35, close_hold_s=0.0, transport_speed_m_s=0.3)
        scores["reflex"] += run(make("standard", s, **weak), condition=reflex_only, seed=s,
                                limit_s=20.0).score
        scores["none"] += run(make("standard", s, **weak), condition="standard", seed=s,
                              limit_s=20.0).score
    assert scores["reflex"] > scores["none"], scores


def test_participants_sees_only_what_a_person_senses():
    """The participants package imports nothing that could read the simulator."""
    root = Path(__file__).resolve().parents[2] / "src" / "myotact" / "participants"
    allowed = {"myotact.signals", "myotact.config", "myotact.participants"}
    for f in root.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for n in names:
                top = n.split(".")[0]
                assert top in {"numpy", "scipy", "math", "dataclasses", "collections", "enum",
                               "__future__", "myotact", "typing"}, (f.name, n)
                if top == "myotact":
                    assert any(n == a or n.startswith(a + ".") for a in allowed), (f.name, n)


def test_bad_arguments():
    p = make("standard", 0)
    cfg = Config.default()
    bench = Bench(cfg, seed=0)
    ctrl = Controller(cfg, "standard")
    with pytest.raises(ValueError, match="limit_s"):
        run_trial(p, bench, ctrl, limit_s=-1.0, rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        run_trial(p, bench, ctrl, limit_s=1.0, rng=0)
