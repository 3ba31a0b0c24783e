"""The compiled trial loop (myotact.study.fastloop) is the Python trial loop: the same signals,
events, scores and times, bit for bit, on closed-loop trials of simulated participants (the
reference: Controller + Bench(compiled=False), every tick in Python); and its scorer is
TrialScorer on recorded trajectories."""
import math

import numpy as np
import pytest

from myotact.bench import Bench
from myotact.config import Config
from myotact.control import Controller
from myotact.control.fast import FastController
from myotact.participants import draw_cohort
from myotact.study import fastloop
from myotact.study.runner import assign_conditions
from myotact.study.scoring import ScoringGeometry, TrialScorer
from myotact.study.trial import calibrate_participant, run_trial

pytestmark = pytest.mark.skipif(not fastloop.AVAILABLE, reason="MuJoCo's shared library")

CFG = Config.default()


def _setup(seed, index, compiled):
    p = draw_cohort(16, seed, CFG)[index]
    p.condition = assign_conditions(16, seed, ("standard", "tactile"))[index]
    cal = calibrate_participant(p, CFG)
    cfg = CFG.replace(calibration=cal.as_config_section())
    bench = Bench(cfg, seed=seed, compiled=compiled)
    ctrl = (FastController if compiled else Controller)(cfg, p.condition)
    return p, bench, ctrl


def _trials(seed, index, compiled, rngs, limit_s):
    p, bench, ctrl = _setup(seed, index, compiled)
    return [run_trial(p, bench, ctrl, limit_s=limit_s, rng=np.random.default_rng(r))
            for r in rngs], bench


def _assert_identical(a, b):
    assert (a.steps, a.score, a.success, a.time_remaining) == (
        b.steps, b.score, b.success, b.time_remaining)
    assert (a.fast_slips, a.slow_slips, a.rezeros, a.attempts) == (
        b.fast_slips, b.slow_slips, b.rezeros, b.attempts)
    assert np.array_equal(a.milestone_times_s, b.milestone_times_s, equal_nan=True)
    assert a.extra["phases"] == b.extra["phases"]
    assert a.extra["events"] == b.extra["events"]
    assert a.signals.keys() == b.signals.keys()
    for name in a.signals:
        assert np.array_equal(a.signals[name], b.signals[name], equal_nan=True), name


def test_a_short_trial_is_the_reference_trial_and_the_physics_state_agrees():
    (a,), ba = _trials(0, 3, False, [0], 6.0)
    (b,), bb = _trials(0, 3, True, [0], 6.0)
    _assert_identical(a, b)
    assert np.any(a.signals["contact_raw"] > 0) or np.any(a.signals["pressure"] > 0.5)
    assert ba.data.time == bb.data.time
    assert np.array_equal(ba.data.qpos, bb.data.qpos)
    assert np.array_equal(ba.data.act, bb.data.act)
    assert ba._k == bb._k and ba._motor == bb._motor     # noise index, last motor command


@pytest.mark.slow
def test_trials_with_a_success_slips_and_pulses_are_the_reference_trials():
    """Seed 0: a tactile participant's first trials. At least one ends at the experimenter's
    button (the compiled loop stops in the same tick) and at least one has slip detections."""
    rngs = [0, 2]
    ref, _ = _trials(0, 3, False, rngs, 60.0)
    fast, _ = _trials(0, 3, True, rngs, 60.0)
    for a, b in zip(ref, fast):
        _assert_identical(a, b)
    assert any(r.success and r.steps < 60_000 for r in ref), [r.score for r in ref]
    assert any(r.fast_slips + r.slow_slips > 0 for r in ref)


def _trajectory(rng, n=6000):
    """A carried object: lifted out of the start bin, moved to the end bin, set down, released,
    with marker noise, a dropped marker and a pause of the scorer's calls."""
    g = ScoringGeometry()
    t = np.arange(n) * 0.001
    s = np.clip((t - 0.5) / 2.0, 0, 1)
    x = g.end_center_m[0] * s
    z = g.end_floor_z_m + 0.5 * g.object_length_m + 0.1 * np.sin(np.pi * s)
    pos = np.column_stack((x, np.zeros(n), z)) + rng.normal(0, 0.0005, (n, 3))
    pos[1000:1003] = np.nan
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)) + rng.normal(0, 0.001, (n, 4))
    hand_open = t > 3.3
    return g, t, pos, quat, hand_open


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_scorer_is_the_trial_scorer(seed):
    g, t, pos, quat, hand_open = _trajectory(np.random.default_rng(seed))
    ref = TrialScorer(g)
    G, S, RN, RO = fastloop.scorer_arrays(TrialScorer(g), 0.001)
    done = None
    for i in range(t.size):
        if 1500 < i < 1600:
            continue                                   # the loop's gate: no call, a pause
        _, ok = ref.update(t[i], pos[i], hand_open[i], quat[i])
        st = fastloop._score(t[i], *pos[i], *quat[i], bool(hand_open[i]), G, S, RN, RO)
        assert st == 0
        assert S[0] == ref.score and bool(S[1]) == ok
        if ok:
            done = i
            break
    assert done is not None, "the synthetic trajectory should be placed"
    out = TrialScorer(g)
    fastloop.scorer_result(out, S)
    r, c = ref.result, out.result
    assert (r.score, r.success, r.success_time_s) == (c.score, c.success, c.success_time_s)
    assert r.milestone_times_s == c.milestone_times_s
    assert all(math.isfinite(v) for v in c.milestone_times_s)


def test_a_zero_quaternion_is_reported():
    G, S, RN, RO = fastloop.scorer_arrays(TrialScorer(ScoringGeometry()), 0.001)
    assert fastloop._score(0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, False, G, S, RN, RO) == -1


def test_without_the_shared_library_the_python_loop_runs_the_same_trial(monkeypatch):
    """fastloop.AVAILABLE false (no libmujoco found): run_trial takes its Python ticks, with
    the compiled controller and bench, and the trial is the same."""
    (a,), _ = _trials(0, 3, True, [0], 4.0)
    monkeypatch.setattr(fastloop, "AVAILABLE", False)
    calls = []
    monkeypatch.setattr(fastloop, "run_ticks", lambda *a: calls.append(1))
    (b,), _ = _trials(0, 3, True, [0], 4.0)
    assert not calls
    _assert_identical(a, b)


def test_a_limit_inside_a_period_leaves_the_synthesiser_as_the_reference_does():
    """The fused period (fastloop.run_period) synthesises the whole period's sEMG block, as the
    reference's ``emg_block(period)`` does, and runs the ticks left: after a trial of 4.505 s
    the participant's synthesiser is in the reference's state, and so the next trial (which
    crosses the bench's noise block) is the reference's trial."""
    pa, ba, ca = _setup(0, 3, False)
    pb, bb, cb = _setup(0, 3, True)
    calls = []
    run = fastloop.CompiledTicks.period

    def counted(self, *a):
        calls.append(1)
        return run(self, *a)
    fastloop.CompiledTicks.period = counted
    try:
        for r, lim in ((0, 4.505), (1, 5.0)):
            a = run_trial(pa, ba, ca, limit_s=lim, rng=np.random.default_rng(r))
            b = run_trial(pb, bb, cb, limit_s=lim, rng=np.random.default_rng(r))
            _assert_identical(a, b)
            assert np.array_equal(pa.emg._S, pb.emg._S) and np.array_equal(pa.emg._I, pb.emg._I)
    finally:
        fastloop.CompiledTicks.period = run
    assert len(calls) >= 950                         # the compiled trials took the fused period


@pytest.mark.parametrize("bad", ["target", "quaternion", "intent", "short target"])
def test_a_bad_action_raises_the_reference_error(bad):
    """An action the bench or the synthesiser rejects (or that is not 3 + 4 numbers): the fused
    period runs nothing of it and the reference's own steps raise their error (the same
    message on either path)."""
    messages = []
    for compiled in (False, True):
        p, bench, ctrl = _setup(0, 3, compiled)
        act = p.act

        def broken(*a, _act=act, **k):
            out = _act(*a, **k)
            if a[0].t >= 0.5:
                if bad == "target":
                    out.wrist_pos = out.wrist_pos + np.array([np.nan, 0.0, 0.0])
                elif bad == "quaternion":
                    out.wrist_quat = np.zeros(4)
                elif bad == "short target":
                    out.wrist_pos = out.wrist_pos[:2]
                else:
                    out.flexor = math.inf
            return out
        p.act = broken
        with pytest.raises(ValueError) as e:
            run_trial(p, bench, ctrl, limit_s=2.0, rng=np.random.default_rng(0))
        messages.append(str(e.value))
    assert messages[0] == messages[1]
    assert {"target": "wrist target position", "quaternion": "quaternion",
            "intent": "not finite", "short target": "values to unpack"}[bad] in messages[0]


def test_the_kernels_cache_is_flushed_when_a_kernel_they_call_changes(monkeypatch):
    """numba keys a cached kernel on its own file: after an edit of bench/fast.py (here: a
    stamp that no longer matches), fastloop's kernels that compile it in are flushed; with
    the stamp current, nothing is."""
    from pathlib import Path
    stamp = Path(fastloop.run_ticks._cache.cache_path) / fastloop.STAMP
    if not stamp.exists():
        pytest.skip("numba's cache is not writable here")
    assert fastloop.refresh_cache() is False
    flushed = []
    for kernel in fastloop._CALLERS:
        monkeypatch.setattr(kernel._cache, "flush", lambda k=kernel: flushed.append(k))
    current = stamp.read_text()
    stamp.write_text("sources of an older bench/fast.py")
    try:
        assert fastloop.refresh_cache() is True
        assert flushed == list(fastloop._CALLERS) and stamp.read_text() == current
    finally:
        stamp.write_text(current)
