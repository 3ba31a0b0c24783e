"""Calibration (SYSTEM.md §3.2, paper §II-B-1): offsets, the threshold rules, re-zero, errors."""
import numpy as np
import pytest

from myotact.config import Config
from myotact.control import Calibration, CalibrationError, Controller, calibrate, rezero

ENV_OFF = Config.default().replace(emg={"envelope": False})


def const(f, x, n=500):
    return np.tile([f, x], (n, 1)).astype(float)


def test_hand_worked_thresholds():
    # rest (0.1, 0.2) -> offsets (-0.1, -0.2); corrected flexion MVC (1.0, 0.2), extension (0.2, 0.8)
    cal = calibrate(const(0.1, 0.2), const(1.1, 0.4), const(0.3, 1.0), ENV_OFF)
    assert cal.offset_flexor == pytest.approx(-0.1)
    assert cal.offset_extensor == pytest.approx(-0.2)
    assert cal.upper_flexor == pytest.approx(0.5)      # 50 % of 1.0
    assert cal.lower_flexor == pytest.approx(0.2)      # max(0.2, 5 % of 1.0)
    assert cal.upper_extensor == pytest.approx(0.4)    # 50 % of 0.8
    assert cal.lower_extensor == pytest.approx(0.2)    # max(0.2, 5 % of 0.8)


def test_five_percent_floor():
    # corrected: flexion (2.0, 0.01), extension (0.01, 1.0): lower = 5 % of the own MVC
    cal = calibrate(const(0.0, 0.0), const(2.0, 0.01), const(0.01, 1.0), ENV_OFF)
    assert cal.lower_flexor == pytest.approx(0.1)
    assert cal.lower_extensor == pytest.approx(0.05)


def test_means_are_of_whole_windows():
    rest = np.column_stack([np.linspace(0, 0.2, 1001), np.full(1001, 0.05)])
    cal = calibrate(rest, const(1.1, 0.05), const(0.1, 0.65), ENV_OFF)
    assert cal.offset_flexor == pytest.approx(-0.1)
    assert cal.upper_flexor == pytest.approx(0.5)


def test_impossible_calibration_names_channel_and_values():
    # extensor barely moves in its MVC: corrected (0.3 during flexion, 0.4 in extension MVC)
    with pytest.raises(CalibrationError) as exc:
        calibrate(const(0.0, 0.0), const(1.0, 0.3), const(0.1, 0.4), ENV_OFF)
    msg = str(exc.value)
    assert "extensor" in msg and "0.2" in msg and "0.3" in msg   # upper 0.2 vs lower 0.3


def test_nothing_half_applied():
    ctrl = Controller(ENV_OFF, "standard")
    before = ctrl.calibration
    with pytest.raises(CalibrationError):
        ctrl.set_calibration(calibrate(const(0, 0), const(1.0, 0.9), const(0.9, 1.0), ENV_OFF))
    assert ctrl.calibration == before


def test_as_config_section_round_trips():
    cal = calibrate(const(0.1, 0.2), const(1.1, 0.4), const(0.3, 1.0), ENV_OFF)
    cfg = ENV_OFF.replace(calibration=cal.as_config_section())
    assert Calibration.from_config(cfg.calibration) == cal
    assert Controller(cfg).calibration == cal
    assert Config.from_toml(cfg.to_toml()).calibration == cfg.calibration


def test_rezero_keeps_thresholds():
    cal = Calibration(-0.1, -0.2, 0.2, 0.5, 0.2, 0.4)
    new = rezero(cal, const(0.15, 0.3, 100))
    assert (new.offset_flexor, new.offset_extensor) == pytest.approx((-0.15, -0.3))
    assert (new.lower_flexor, new.upper_flexor, new.lower_extensor, new.upper_extensor) == \
        (0.2, 0.5, 0.2, 0.4)
    ctrl = Controller(ENV_OFF.replace(calibration=cal.as_config_section()))
    ctrl.rezero(const(0.15, 0.3, 100))
    assert ctrl.calibration == new


def test_raw_windows_with_envelope_on(rng):
    """Raw sEMG: σ-amplitude white noise; band-passed its mean |x| ≈ σ·sqrt(2/π)·sqrt(430/500)."""
    cfg = Config.default()
    n = 5000
    rest = rng.normal(0, 0.01, (n, 2))
    flex = rng.normal(0, 1, (n, 2)) * [1.0, 0.2]
    ext = rng.normal(0, 1, (n, 2)) * [0.2, 0.8]
    cal = calibrate(rest, flex, ext, cfg)
    gain = np.sqrt(2 / np.pi) * np.sqrt(430 / 500)
    assert cal.upper_flexor == pytest.approx(0.5 * gain, rel=0.05)
    assert cal.upper_extensor == pytest.approx(0.4 * gain, rel=0.05)
    assert cal.lower_flexor == pytest.approx(0.2 * gain, rel=0.1)
    assert cal.offset_flexor == pytest.approx(-0.01 * gain, rel=0.1)


def test_bad_windows_are_errors():
    with pytest.raises(CalibrationError, match="rest window.*non-finite"):
        calibrate(np.array([[np.nan, 0.0]] * 10), const(1, 0), const(0, 1), ENV_OFF)
    with pytest.raises(CalibrationError, match=r"flexion window: expected an \(n, 2\)"):
        calibrate(const(0, 0), np.zeros(5), const(0, 1), ENV_OFF)
    with pytest.raises(CalibrationError, match="settle"):
        calibrate(np.zeros((10, 2)), np.zeros((10, 2)), np.zeros((10, 2)), Config.default())
