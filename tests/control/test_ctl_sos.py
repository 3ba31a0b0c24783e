"""The hand-rolled biquad recursion is scipy.signal.sosfilt, bit for bit, in any chunking."""
import numpy as np
import pytest
import scipy.signal

from myotact.control.sos import SosCascade, butter_sos, notch_sos

SOS = {
    "bandpass 4th 20-450": lambda: scipy.signal.butter(4, [20, 450], "bandpass", fs=1000,
                                                        output="sos"),
    "lowpass 2nd 5 Hz": lambda: scipy.signal.butter(2, 5, fs=1000, output="sos"),
    "lowpass 2nd 30 Hz": lambda: scipy.signal.butter(2, 30, fs=1000, output="sos"),
    "notch 50 Hz": lambda: notch_sos(50.0, 30.0, 1000.0),
}


@pytest.mark.parametrize("name", SOS)
def test_step_equals_sosfilt_bitwise(name, rng):
    sos = SOS[name]()
    x = rng.normal(0, 1, 5000)
    x[1000:1010] = 0.0
    ref = scipy.signal.sosfilt(sos, x)
    c = SosCascade(sos)
    y = np.array([c.step(v) for v in x.tolist()])
    assert np.array_equal(y, ref)


@pytest.mark.parametrize("name", SOS)
def test_chunked_and_mixed_equal_whole(name, rng):
    sos = SOS[name]()
    x = rng.normal(0, 1, 3000)
    ref = scipy.signal.sosfilt(sos, x)
    c = SosCascade(sos)
    out, i = [], 0
    for n in rng.integers(1, 200, 100):
        seg = x[i:i + n]
        if seg.size == 0:
            break
        if n % 2:          # odd chunks tick by tick, even ones block-wise
            out.extend(c.step(v) for v in seg.tolist())
        else:
            out.extend(c.process(seg).tolist())
        i += n
    out.extend(c.process(x[i:]).tolist())
    assert np.array_equal(np.array(out), ref)


def test_butter_helper_is_scipy_butter():
    assert np.array_equal(butter_sos(4, [20, 450], "bandpass", 1000.0),
                          scipy.signal.butter(4, [20, 450], "bandpass", fs=1000, output="sos"))


def test_empty_cascade_passes_through():
    c = SosCascade(None)
    assert c.step(1.25) == 1.25
    assert np.array_equal(c.process(np.array([1.0, 2.0])), [1.0, 2.0])


def test_pressure_lowpass_is_minus_3_db_at_cutoff_and_never_overshoots():
    from myotact.control.pressure import pressure_sos
    sos = pressure_sos(30.0, 1000.0)
    _, h = scipy.signal.sosfreqz(sos, worN=[30.0], fs=1000.0)
    assert abs(h[0]) == pytest.approx(1 / np.sqrt(2), rel=5e-3)   # bilinear warping: 0.25 %
    step = scipy.signal.sosfilt(sos, np.ones(500))
    assert np.all(np.diff(step) >= -1e-15) and step.max() <= 1.0 + 1e-12
