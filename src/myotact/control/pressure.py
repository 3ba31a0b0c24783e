"""Pressure filtering for slip detection and the grasp state (SYSTEM.md §3.6, §9 steps 3, 6)."""
from __future__ import annotations

import numpy as np

from myotact.config import PressureConfig
from myotact.control.sos import SosCascade, butter_sos
from myotact.signals import RATE_HZ

__all__ = ["PressureFilter", "GraspDetector", "hold_last_good"]


class PressureFilter:
    """Causal 2nd-order Butterworth low-pass of the pressure (``lowpass_hz``; 0 = off → raw).

    ``step`` per tick (plain floats) and ``process`` per block share one state.
    """

    __slots__ = ("cascade",)

    def __init__(self, cfg: PressureConfig, rate_hz: float = RATE_HZ):
        if cfg.lowpass_hz:
            if not cfg.lowpass_hz < rate_hz / 2.0:
                raise ValueError(f"[pressure] lowpass_hz = {cfg.lowpass_hz}: expected 0 (off) or "
                                 f"below {rate_hz / 2.0} Hz (half the rate)")
            self.cascade = SosCascade(butter_sos(2, cfg.lowpass_hz, "lowpass", rate_hz))
        else:
            self.cascade = SosCascade(None)

    def reset(self) -> None:
        self.cascade.reset()

    def step(self, p: float) -> float:
        return self.cascade._step(p)

    def process(self, p: np.ndarray) -> np.ndarray:
        return self.cascade.process(p)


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
    """Replace each non-finite sample by the last finite one before it (``initial`` if none).

    This is what every block of the online controller does with a NaN/missing input sample.
    """
    x = np.asarray(x, dtype=float)
    good = np.isfinite(x)
    if good.all():
        return x.copy()
    idx = np.where(good, np.arange(x.size), -1)
    np.maximum.accumulate(idx, out=idx)
    out = np.where(idx >= 0, x[np.maximum(idx, 0)], initial)
    return out
