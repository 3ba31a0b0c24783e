"""Synthetic sEMG: spectrum, envelope, crosstalk, activation dynamics, chunking, seeding."""
import numpy as np
import pytest
from scipy import signal

from myotact.participants.emg import EmgParams, EmgSynth

FS = 1000.0


def _envelope(x):
    """Reference envelope of SYSTEM.md §3.1 (band-pass 20–450 Hz, rectify, 5 Hz low-pass)."""
    bp = signal.butter(4, [20, 450], btype="bandpass", fs=FS, output="sos")
    lp = signal.butter(2, 5.0, fs=FS, output="sos")
    return signal.sosfilt(lp, np.abs(signal.sosfilt(bp, x, axis=0)), axis=0)


def _synth(seed=0, **kw):
    return EmgSynth(EmgParams(**kw), np.random.default_rng(seed))


def test_most_power_in_20_450_hz():
    x = _synth().hold(0.5, 0.0, 10.0)[:, 0]
    f, p = signal.welch(x, fs=FS, nperseg=1024)
    frac = p[(f >= 20) & (f <= 450)].sum() / p.sum()
    assert frac > 0.95
    peak = f[np.argmax(p)]
    assert 30 <= peak <= 200          # sEMG power peaks in the 50–150 Hz region


def test_envelope_follows_activation():
    s = _synth(1)
    # a staircase of intents, each held 1 s
    levels = [0.0, 0.1, 0.4, 0.2, 0.8, 0.05, 0.6, 0.0]
    x = np.concatenate([s.hold(a, 0.0, 1.0) for a in levels])
    env = _envelope(x)[:, 0]
    means = np.array([env[i * 1000 + 500:(i + 1) * 1000].mean() for i in range(len(levels))])
    # amplitude ∝ sqrt(activation) (Shwedyk: variance ∝ force)
    r = np.corrcoef(means, np.sqrt(levels))[0, 1]
    assert r > 0.99
    assert np.all(np.diff(np.argsort(means)) != 0)
    assert means[4] > means[2] > means[3] > means[1] > means[0]


def test_mvc_amplitude_and_crosstalk():
    s = _synth(2, mvc_rms_flexor_v=0.8, mvc_rms_extensor_v=0.4, crosstalk_fx=0.25,
               crosstalk_xf=0.15)
    x = s.hold(1.0, 0.0, 5.0)[500:]
    rms = np.sqrt(np.mean(x ** 2, axis=0))
    assert rms[0] == pytest.approx(0.8, rel=0.08)
    # extensor electrode reads 15 % of the flexor source
    assert rms[1] == pytest.approx(0.15 * 0.8, rel=0.1)
    rest = s.hold(0.0, 0.0, 3.0)[1000:]
    assert np.sqrt(np.mean(rest ** 2, axis=0)).max() < 0.02   # baseline + drift floor only


def test_onset_faster_than_offset():
    s = _synth(3)
    s.synthesise(1.0, 0.0, 50)
    on = s.activation[0]
    s.hold(1.0, 0.0, 0.5)
    s.synthesise(0.0, 0.0, 50)
    off = 1.0 - s.activation[0]
    assert on > off                   # more of the way after 50 ms when rising than falling


def test_chunked_equals_whole_and_seeded():
    a = _synth(4).synthesise(0.3, 0.1, 1000)
    s = _synth(4)
    b = np.concatenate([s.synthesise(0.3, 0.1, n) for n in (7, 93, 250, 1, 649)])
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    c = _synth(5).synthesise(0.3, 0.1, 1000)
    assert not np.allclose(a, c)


def test_drift_raises_rest_envelope():
    s = _synth(6, offset_bias_per_10min=0.05, offset_walk_per_sqrt_10min=0.0,
               gain_walk_per_sqrt_h=0.0)
    early = _envelope(s.hold(0.0, 0.0, 2.0))[1000:].mean(axis=0)
    s.hold(0.0, 0.0, 600.0, block=1000)      # ten minutes
    late = _envelope(s.hold(0.0, 0.0, 2.0))[1000:].mean(axis=0)
    assert np.all(late > 3 * early)


def test_bad_intent_rejected():
    with pytest.raises(ValueError, match="not finite"):
        _synth().synthesise(float("nan"), 0.0, 10)


class _NumpyReference:
    """The block arithmetic of EmgSynth.synthesise written with numpy (the compiled samples'
    reference): same noise rows, same drift grid; explicit crosstalk sums (a BLAS product may
    fuse multiply-adds)."""

    def __init__(self, synth):
        self.s = synth

    def synthesise(self, u_f, u_x, n):
        s = self.s
        intent = np.clip([u_f, u_x], 0.0, 1.0)
        a0 = s._act
        tau = np.where(intent >= a0, s.p.tau_on_s, s.p.tau_off_s)
        k = np.arange(1, n + 1)[:, None] * s.dt
        act = intent + (a0 - intent) * np.exp(-k / tau)
        bi = s._noise_rows(n)
        rows = s._buf[bi:bi + n]
        src = rows[:, :2] * np.sqrt(act) * s._mvc
        mix = s._mix
        elec = np.column_stack((src[:, 0] * mix[0, 0] + src[:, 1] * mix[0, 1],
                                src[:, 0] * mix[1, 0] + src[:, 1] * mix[1, 1]))
        out = np.empty((n, 2))
        i = 0
        while i < n:
            j = min(n, i + s.DRIFT_STEP - s._n_done % s.DRIFT_STEP)
            gain = np.array([np.exp(g) for g in s.log_gain.tolist()])
            out[i:j] = elec[i:j] * gain + rows[i:j, 2:4] * (s.drift_floor * s._mvc) + rows[i:j, 4:]
            s._n_done += j - i
            if s._n_done % s.DRIFT_STEP == 0:          # the drift's step
                dt_s = s.DRIFT_STEP * s.dt
                p = s.p
                z = s._rng_drift.standard_normal(4)
                s.log_gain += p.gain_walk_per_sqrt_h * np.sqrt(dt_s / 3600.0) * z[:2]
                s.drift_floor += (p.offset_bias_per_10min * dt_s / 600.0
                                  + p.offset_walk_per_sqrt_10min * np.sqrt(dt_s / 600.0) * z[2:])
                np.clip(s.drift_floor, 0.0, 1.0, out=s.drift_floor)
            i = j
        s._bi = bi + n
        s._act = act[-1].copy()
        return out


def test_compiled_samples_equal_the_numpy_reference():
    kw = dict(crosstalk_fx=0.23, crosstalk_xf=0.17, offset_walk_per_sqrt_10min=0.3,
              gain_walk_per_sqrt_h=2.0)
    fast, ref = _synth(3, **kw), _NumpyReference(_synth(3, **kw))
    r = np.random.default_rng(9)
    for i in range(1500):
        n = int(r.integers(1, 250)) if i % 7 == 0 else 10
        f, x = r.uniform(-0.1, 1.1, 2)
        a, b = fast.synthesise(f, x, n), ref.synthesise(f, x, n)
        assert np.array_equal(a, b), (i, n)
    assert np.array_equal(fast.activation, ref.s.activation)
    assert np.array_equal(fast.log_gain, ref.s.log_gain) and fast._n_done == ref.s._n_done
    assert np.array_equal(fast.drift_floor, ref.s.drift_floor) and np.any(fast.drift_floor > 0)
