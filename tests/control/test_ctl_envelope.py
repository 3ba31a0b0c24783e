"""sEMG envelope (SYSTEM.md §3.1): causal, chunk-invariant, switchable off."""
import numpy as np
import scipy.signal

from myotact.config import Config
from myotact.control import EnvelopeFilter


def test_chunked_equals_whole_equals_tick_by_tick(rng):
    cfg = Config.default().replace(emg={"notch_hz": 50.0})
    x = rng.normal(0, 0.5, (4000, 2))
    whole = EnvelopeFilter(cfg).process(x)
    f = EnvelopeFilter(cfg)
    chunks = np.vstack([f.process(c) for c in np.array_split(x, [1, 7, 500, 501, 2333])])
    g = EnvelopeFilter(cfg)
    ticks = np.array([g.step(a, b) for a, b in x.tolist()])
    assert np.array_equal(chunks, whole)
    assert np.array_equal(ticks, whole)


def test_matches_scipy_pipeline(rng):
    """Band-pass butter(4, [20, 450]) -> |.| -> butter(2, 5 Hz) low-pass (§3.1)."""
    x = rng.normal(0, 1, (3000, 2))
    bp = scipy.signal.butter(4, [20, 450], "bandpass", fs=1000, output="sos")
    lp = scipy.signal.butter(2, 5, fs=1000, output="sos")
    ref = scipy.signal.sosfilt(lp, np.abs(scipy.signal.sosfilt(bp, x, axis=0)), axis=0)
    assert np.allclose(EnvelopeFilter(Config.default()).process(x), ref, rtol=0, atol=1e-15)


def test_envelope_of_a_sine_is_its_mean_rectified_value():
    """A 97.3 Hz sine of amplitude 1 V (inside the pass band) has mean |x| = 2/π V."""
    t = np.arange(6000) / 1000.0
    x = np.sin(2 * np.pi * 97.3 * t)
    env = EnvelopeFilter(Config.default()).process(np.column_stack([x, 0.5 * x]))
    steady = env[3000:].mean(axis=0)
    assert np.allclose(steady, [2 / np.pi, 1 / np.pi], rtol=0.01)


def test_notch_removes_mains():
    t = np.arange(6000) / 1000.0
    x = np.sin(2 * np.pi * 50 * t)
    x2 = np.column_stack([x, x])
    plain = EnvelopeFilter(Config.default()).process(x2)[3000:, 0].mean()
    notched = EnvelopeFilter(Config.default().replace(emg={"notch_hz": 50.0})).process(x2)
    assert notched[3000:, 0].mean() < 0.02 * plain


def test_switched_off_is_identity():
    cfg = Config.default().replace(emg={"envelope": False})
    f = EnvelopeFilter(cfg)
    x = np.array([[0.1, 0.2], [0.3, -0.4]])
    assert np.array_equal(f.process(x), x)
    assert f.step(0.3, 0.7) == (0.3, 0.7)


def test_bad_block_shape_is_an_error():
    import pytest
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        EnvelopeFilter().process(np.zeros(10))
