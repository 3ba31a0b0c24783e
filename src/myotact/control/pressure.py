"""Pressure filtering for slip detection and the grasp state (SYSTEM.md §3.6, §9 steps 3, 6)."""
from __future__ import annotations

import numpy as np

from myotact.config import PressureConfig
from myotact.control.sos import SosCascade, butter_sos
from myotact.signals import RATE_HZ

__all__ = ["PressureFilter", "GraspDetector", "hold_last_good", "pressure_sos", "INPUT_LIMIT_V"]

#: An input sample beyond ±this (V) is no reading these sensors can produce: treated as broken
#: (a fault tick), like NaN. It also keeps every filter state bounded for any finite input.
INPUT_LIMIT_V = 1000.0


#: Each first-order stage of the critically damped low-pass sits at fc / sqrt(sqrt(2) − 1), so
#: that the cascade of two is −3 dB at fc.
_CRITICAL_STAGE = 1.0 / np.sqrt(np.sqrt(2.0) - 1.0)


def pressure_sos(lowpass_hz: float, rate_hz: float = RATE_HZ) -> np.ndarray:
    """Sections of the pressure low-pass: 2nd-order critically damped (two identical
    first-order Butterworth stages), −3 dB at ``lowpass_hz``."""
    one = butter_sos(1, lowpass_hz * _CRITICAL_STAGE, "lowpass", rate_hz)
    return np.vstack([one, one])


class PressureFilter:
    """Causal low-pass of the pressure for slip detection (``lowpass_hz``; 0 = off → raw).

    2nd-order and critically damped (two cascaded first-order stages, −3 dB at ``lowpass_hz``)
    rather than Butterworth: its step response has no overshoot, so the fast pressure rise of a
    grasp onset is never followed by a filtered *drop* that the fast-slip detector would take
    for a slip (a 2nd-order Butterworth overshoots 4.3 % and rings back: −6 V/s after a 2 V
    step at 30 Hz). ``step`` per tick (plain floats) and ``process`` per block share one state.
    """

    __slots__ = ("cascade", "step")

    def __init__(self, cfg: PressureConfig, rate_hz: float = RATE_HZ):
        if cfg.lowpass_hz:
            if not cfg.lowpass_hz < rate_hz / 2.0:
                raise ValueError(f"[pressure] lowpass_hz = {cfg.lowpass_hz}: expected 0 (off) or "
                                 f"below {rate_hz / 2.0} Hz (half the rate)")
            if not cfg.lowpass_hz * _CRITICAL_STAGE < rate_hz / 2.0:
                raise ValueError(f"[pressure] lowpass_hz = {cfg.lowpass_hz}: expected at most "
                                 f"{rate_hz / 2.0 / _CRITICAL_STAGE:.1f} Hz at {rate_hz} Hz")
            self.cascade = SosCascade(pressure_sos(cfg.lowpass_hz, rate_hz))
        else:
            self.cascade = SosCascade(None)
        #: ``step(p) -> p_f``: one tick (plain floats)
        self.step = self.cascade.step

    def reset(self) -> None:
        self.cascade.reset()

    def process(self, p: np.ndarray) -> np.ndarray:
        return self.cascade.process(p)

    def __getstate__(self):
        return self.cascade

    def __setstate__(self, cascade) -> None:
        self.cascade = cascade
        self.step = cascade.step


class GraspDetector:
    """Grasp iff ``p ≥ p_grasp_v``; ``ticks`` = ticks since the onset of the current run
    (0 in the onset tick)."""

    __slots__ = ("p_grasp_v", "grasp", "ticks")

    def __init__(self, p_grasp_v: float):
        self.p_grasp_v = p_grasp_v
        self.reset()

    def reset(self) -> None:
        self.grasp = False
        self.ticks = 0

    def step(self, p: float) -> bool:
        if p >= self.p_grasp_v:
            if self.grasp:
                self.ticks += 1
            else:
                self.grasp = True
                self.ticks = 0
            return True
        self.grasp = False
        self.ticks = 0
        return False


def hold_last_good(x: np.ndarray, initial: float = 0.0) -> np.ndarray:
    """Replace each broken sample (NaN, ±inf, beyond ±``INPUT_LIMIT_V``) by the last good one
    before it (``initial`` if none).

    This is what every block of the online controller does with a NaN/missing input sample.
    """
    x = np.asarray(x, dtype=float)
    with np.errstate(invalid="ignore"):
        good = np.abs(x) < INPUT_LIMIT_V
    if good.all():
        return x.copy()
    idx = np.where(good, np.arange(x.size), -1)
    np.maximum.accumulate(idx, out=idx)
    out = np.where(idx >= 0, x[np.maximum(idx, 0)], initial)
    return out
