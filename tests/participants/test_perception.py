"""Vibrotactile perception: threshold, side discrimination, location, sweep, delay, learning."""
import math

import numpy as np
import pytest

from myotact.participants.perception import (CuePerception, PerceptionParams, TactorPerception,
                                             learning_factor)

DT = 0.01


def _run(tp, amp, hz_fn, palmar, dur_s, t0=0.0):
    """Feed a contact of duration dur_s; palmar → |sin(2π·4.75 Hz·t)| envelope."""
    t = t0
    pc = None
    while t < t0 + dur_s:
        if palmar:
            ts = np.linspace(t - t0, t - t0 + DT, 10)
            env = np.abs(np.sin(2 * np.pi * 4.75 * ts))
            lo, hi = env.min(), env.max()
        else:
            lo = hi = 1.0
        pc = tp.update(t, amp, hz_fn(t - t0), lo, hi)
        t += DT
    return pc


def _side_accuracy(params, amp, dur, trial, n=200, seed=0):
    rng = np.random.default_rng(seed)
    ok = 0
    for i in range(n):
        palmar = bool(i % 2)
        tp = TactorPerception(params, rng, trial=trial)
        pc = _run(tp, amp, lambda t: 250.0, palmar, dur)
        ok += pc.side == (1 if palmar else 2)
    return ok / n


def test_detection_threshold():
    p = PerceptionParams(threshold_db=-30.0, reaction_s=0.3)
    rng = np.random.default_rng(0)
    strong = _run(TactorPerception(p, rng), 0.5 * 10 ** (-20 / 20), lambda t: 250.0, False, 1.0)
    weak = _run(TactorPerception(p, rng), 0.5 * 10 ** (-40 / 20), lambda t: 250.0, False, 1.0)
    assert strong.felt and not weak.felt


def test_reaction_delay():
    p = PerceptionParams(reaction_s=0.35)
    tp = TactorPerception(p, np.random.default_rng(0))
    assert not _run(tp, 0.4, lambda t: 250.0, False, 0.30).felt
    assert _run(tp, 0.4, lambda t: 250.0, False, 0.1, t0=0.30).felt


def test_non_perceiver_feels_nothing():
    p = PerceptionParams(threshold_db=20.0, perceives_tactor=False)
    assert not _run(TactorPerception(p, np.random.default_rng(0)), 0.5, lambda t: 250.0,
                    True, 2.0).felt


def test_side_discrimination_strong_cue_and_learning():
    p = PerceptionParams(reaction_s=0.2)
    trained = _side_accuracy(p, 0.45, 1.0, trial=100)
    novice = _side_accuracy(p, 0.45, 1.0, trial=0)
    # reference: p(correct) 0.90–0.98 above ~10 dB SL and ≥ 300 ms (trained)
    assert 0.85 <= trained <= 1.0
    assert novice < trained
    # weak cue (≈ 3 dB above threshold): toward chance
    weak = _side_accuracy(p, 0.5 * 10 ** (-27 / 20), 1.0, trial=100)
    assert weak < trained - 0.1


def test_location_from_intensity():
    """Proximal contact (high current) reads proximal; distal reads distal (eq. 3 inverted)."""
    p = PerceptionParams(reaction_s=0.2)
    rng = np.random.default_rng(3)
    xs = {}
    for x in (0.1, 0.8):
        amp = 0.5 * math.sqrt(1 - x)
        est = [_run(TactorPerception(p, rng, trial=50), amp, lambda t: 250.0, False, 1.0).x_hat
               for _ in range(60)]
        xs[x] = np.nanmean(est)
    assert xs[0.1] < 0.45 < xs[0.8]


def test_sweep_noticed_after_the_frequency_drop():
    p = PerceptionParams(reaction_s=0.2, weber_frequency=0.2)
    tp = TactorPerception(p, np.random.default_rng(1), trial=100)
    sweep = lambda t: max(150.0, 250.0 - 50.0 * max(0.0, t - 0.5))  # noqa: E731
    assert not _run(tp, 0.4, sweep, True, 0.6).grasp
    assert _run(tp, 0.4, sweep, True, 2.5, t0=0.6).grasp


def test_learning_curve():
    p = PerceptionParams(learn_r0=0.55, learn_rinf=0.9, learn_tau_trials=15)
    assert learning_factor(p, 0) == pytest.approx(0.55)
    assert learning_factor(p, 15) == pytest.approx(0.9 - 0.35 / math.e)
    assert learning_factor(p, 1000) == pytest.approx(0.9)


def test_wrist_push_is_delayed_and_thresholded():
    p = PerceptionParams(wrist_force_threshold_n=1.5, wrist_delay_s=0.2)
    c = CuePerception(p, np.random.default_rng(0))
    weight = np.array([0.0, 0.0, -1.0])     # the hand's weight: felt as normal, not as a push
    c.update(0.0, False, weight)
    c.update(0.05, False, weight)
    assert not c.push
    c.update(0.1, False, weight + [0.0, 1.0, 0.0])
    assert not c.push                      # a brush below threshold goes unnoticed
    c.update(0.2, False, weight + [3.0, 0.0, 0.0])
    c.update(0.3, False, weight + [3.0, 0.0, 0.0])
    assert not c.push                      # not yet: delay
    c.update(0.45, False, weight + [3.0, 0.0, 0.0])
    assert c.push and c.push_dir[0] == pytest.approx(1.0, abs=0.02)
    assert c.push_t == pytest.approx(0.45)


def _numpy_cues(p, forces, seed):
    """The wrist-load percept in numpy's element-wise arithmetic (the formulation the per-float
    code replaced): the load adapts at 0.01 (0.002 while pushed) per period, a push is a change
    of load above the threshold; returns the (norm, push) sequence and the push directions."""
    rng = np.random.default_rng(seed)
    base, raw, thr = None, False, p.wrist_force_threshold_n
    out, dirs = [], []
    for wf in forces:
        wf = np.asarray(wf, float)
        if base is None:
            base = wf.copy()
        dev = wf - base
        base += 0.01 * dev if not raw else 0.002 * dev
        f = float(np.linalg.norm(dev))
        if not raw and f > thr:
            raw = True
            dirs.append(dev / max(f, 1e-9))
        elif raw and f < 0.5 * thr:
            raw = False
            thr = max(0.3, p.wrist_force_threshold_n + rng.normal(0.0, p.wrist_force_noise_n))
        out.append((f, raw))
    return out, dirs


def test_wrist_load_arithmetic_matches_numpy_formulation_exactly():
    """The cue perception runs in Python floats per component; it gives the numpy
    formulation's push states and directions to the bit (a simulated study's trials
    depend on it)."""
    p = PerceptionParams(wrist_force_threshold_n=1.0, wrist_delay_s=0.0)
    rng = np.random.default_rng(3)
    # a hand's weight with noise; every other 0.5 s a push of a few newtons in a random direction
    push = rng.normal(0.0, 2.0, (30, 3)) * (np.arange(30) % 2 == 1)[:, None]
    forces = (np.array([0.1, -0.2, -4.0]) + rng.normal(0.0, 0.05, (1500, 3))
              + np.repeat(push, 50, axis=0))
    c = CuePerception(p, np.random.default_rng(9))
    ref, ref_dirs = _numpy_cues(p, forces, 9)
    dirs, pushed = [], []
    for i, wf in enumerate(forces):
        was = c.push
        c.update(0.01 * i, False, wf)       # no delay: the percept is the raw state
        pushed.append(c.push)
        if c.push and not was:
            dirs.append(c.push_dir)
    assert pushed == [raw for _, raw in ref]
    assert len(dirs) == len(ref_dirs) > 3
    for a, b in zip(dirs, ref_dirs):
        assert np.array_equal(a, b)
