"""TactorSynth: integrated phase (the sweep's instantaneous frequency), peak clamp, rms limit."""
import numpy as np
import pytest

from myotact.config import Config
from myotact.control import Controller, TactorSynth

from conftest import env_config, run_frames


def upward_crossings(i, rate_hz):
    """Times of upward zero crossings, linearly interpolated between samples."""
    k = np.flatnonzero((i[:-1] < 0) & (i[1:] >= 0))
    frac = -i[k] / (i[k + 1] - i[k])
    return (k + frac) / rate_hz


def test_sweep_instantaneous_frequency_250_to_150_in_2_s():
    # palmar contact at X = 0.84 (amp 0.2 A, below the rms limit) with a grasp from tick 0;
    # envelope forced to 1 to see the carrier alone
    rows = [(0.0, 0.0, 1.5, 0.5 + 4 * 0.42)] * 3000
    out = run_frames(Controller(env_config(), "tactile"), rows)
    amp = np.array([c.tactor_amp for c in out])
    hz = np.array([c.tactor_hz for c in out])
    syn = TactorSynth(Config.default())            # 8 kHz
    i = syn.render(amp, hz, np.ones_like(amp))
    assert syn.limited == 0
    tc = upward_crossings(i, 8000.0)
    f_inst = 1.0 / np.diff(tc)
    t_mid = 0.5 * (tc[1:] + tc[:-1])
    expected = np.maximum(150.0, 250.0 - 50.0 * t_mid)
    assert np.max(np.abs(f_inst - expected)) < 1.0             # Hz
    assert f_inst[t_mid < 0.05].mean() == pytest.approx(247.5, abs=1.5)
    assert f_inst[(t_mid > 0.95) & (t_mid < 1.05)].mean() == pytest.approx(200.0, abs=0.5)
    assert f_inst[t_mid > 2.1].mean() == pytest.approx(150.0, abs=0.2)
    # the naive sin(2π f(t) t) has instantaneous frequency f + t·df/dt: 150 Hz at t = 1 s
    t = np.arange(i.size) / 8000.0
    naive = np.sin(2 * np.pi * np.maximum(150.0, 250.0 - 50.0 * t) * t)
    tn = upward_crossings(naive, 8000.0)
    fn = 1.0 / np.diff(tn)
    mid = 0.5 * (tn[1:] + tn[:-1])
    assert fn[(mid > 0.95) & (mid < 1.05)].mean() == pytest.approx(150.0, abs=2.0)


def test_constant_tone_is_a_sampled_sine_with_continuous_phase():
    syn = TactorSynth(Config.default().replace(feedback={"rms_limit_a": 1.0}))
    i = np.concatenate([syn.render_tick(0.3, 250.0, 1.0) for _ in range(100)])
    n = np.arange(i.size)
    assert np.allclose(i, 0.3 * np.sin(2 * np.pi * 250.0 * n / 8000.0), atol=1e-12)


def test_any_rate():
    for rate in (1000.0, 8000.0, 48000.0):
        syn = TactorSynth(Config.default(), render_hz=rate)
        assert syn.render(np.full(10, 0.1), np.full(10, 250.0), np.ones(10)).size == \
            10 * rate / 1000
    with pytest.raises(ValueError, match="whole multiple"):
        TactorSynth(Config.default(), render_hz=44100.0)


def test_peak_clamp():
    cfg = Config.default().replace(feedback={"rms_limit_a": 2.0, "peak_limit_a": 0.3})
    i = TactorSynth(cfg).render(np.full(200, 1.0), np.full(200, 250.0), np.ones(200))
    assert np.max(np.abs(i)) == pytest.approx(0.3)


def test_rms_limit_is_a_budget_over_the_window():
    """0.5 A-peak 250 Hz continuously (0.354 A rms) with a 0.25 A rms limit over 1 s: full
    strength while the window's energy budget lasts, then attenuated to hold 0.25 A rms."""
    syn = TactorSynth(Config.default())
    n = 4000
    i = syn.render(np.full(n, 0.5), np.full(n, 250.0), np.ones(n))
    w = syn.window_n
    c = np.concatenate([[0.0], np.cumsum(i * i)])
    rms = np.sqrt((c[w:] - c[:-w]) / w)
    assert rms.max() <= 0.25 * (1 + 1e-9)
    assert rms[-1] == pytest.approx(0.25, rel=0.01)
    # budget: 0.0625·8000 A²·samples at 0.125 A² per sample -> the first 0.5 s pass unchanged
    assert np.max(np.abs(i[:3900])) == pytest.approx(0.5, rel=1e-6)
    assert np.max(np.abs(i[-800:])) < 0.4
    assert syn.limited > 0


def test_broken_command_renders_silence():
    syn = TactorSynth(Config.default())
    assert not np.any(syn.render_tick(float("nan"), 250.0, 1.0))


@pytest.mark.parametrize("window_s", [1.0, 0.0105, 0.001])
def test_vectorised_render_equals_tick_by_tick(rng, window_s):
    """render() (vectorised, limiter recursion) == render_tick() tick after tick, also when
    continued across calls and with the rms limit engaging and releasing."""
    cfg = Config.default().replace(feedback={"rms_window_s": window_s})
    n = 3000
    amp = np.where((np.arange(n) // 700) % 2 == 0, 0.5, 0.1)
    hz = np.where(np.arange(n) < 1500, 250.0, 150.0 + rng.uniform(0, 100, n))
    env = np.abs(np.sin(2 * np.pi * 4.75 * np.arange(n) / 1000))
    env[:400] = 1.0
    ref_syn = TactorSynth(cfg)
    ref = np.concatenate([ref_syn.render_tick(a, f, e) for a, f, e in zip(amp, hz, env)])
    syn = TactorSynth(cfg)
    got = np.concatenate([syn.render(amp[:1234], hz[:1234], env[:1234]),
                          syn.render(amp[1234:], hz[1234:], env[1234:])])
    assert ref_syn.limited > 0
    # equal to rounding: where the budget is nearly spent g = sqrt(budget / B) magnifies the
    # rounding of the running sums (sqrt of a tiny difference), hence 1 µA, and a few
    # boundary ticks may be counted as limited in one and not the other
    assert np.allclose(got, ref, rtol=0, atol=1e-6)
    assert abs(syn.limited - ref_syn.limited) <= 0.01 * ref_syn.limited + 1
    # and the state carries on the same
    assert np.allclose(syn.render_tick(0.5, 250.0, 1.0), ref_syn.render_tick(0.5, 250.0, 1.0),
                       atol=1e-6)
