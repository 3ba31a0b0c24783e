"""sEMG envelope (SYSTEM.md §3.1): band-pass, optional notch, full-wave rectify, low-pass.

Per channel: 4th-order Butterworth band-pass (``scipy.signal.butter(4, bandpass_hz,
'bandpass')``, i.e. four biquads), an optional second-order IIR notch at ``notch_hz`` with
quality factor ``notch_q``, ``abs``, then a 2nd-order Butterworth low-pass at ``lowpass_hz``.
Causal; the state carries across calls, so ``process`` on chunks == ``process`` on the whole
signal == ``step`` tick by tick (tested).

With ``emg.envelope = false`` the inputs are already envelopes and this stage is the identity.
"""
from __future__ import annotations

import numpy as np

from myotact.config import Config
from myotact.control.sos import SosChain, butter_sos, notch_sos
from myotact.signals import RATE_HZ

__all__ = ["EnvelopeFilter"]


class EnvelopeFilter:
    """Causal two-channel (flexor, extensor) sEMG envelope with state.

    ``process(block)`` takes an ``(n, 2)`` array of raw sEMG (V) and returns the ``(n, 2)``
    envelopes (V); ``step(flexor, extensor)`` does one tick on plain floats. When
    ``config.emg.envelope`` is false both are the identity (inputs are envelopes already).
    """

    __slots__ = ("enabled", "rate_hz", "channels")

    def __init__(self, config: Config | None = None, rate_hz: float = RATE_HZ):
        cfg = (config or Config.default()).emg
        self.enabled = bool(cfg.envelope)
        self.rate_hz = float(rate_hz)
        nyq = self.rate_hz / 2.0
        lo, hi = cfg.bandpass_hz
        if self.enabled:
            if not 0.0 < lo < hi < nyq:
                raise ValueError(f"[emg] bandpass_hz = {[lo, hi]}: edges must satisfy "
                                 f"0 < low < high < {nyq} Hz (half of rate_hz = {rate_hz})")
            if not 0.0 < cfg.lowpass_hz < nyq:
                raise ValueError(f"[emg] lowpass_hz = {cfg.lowpass_hz}: expected 0 < f < {nyq} Hz")
            if cfg.notch_hz and not 0.0 < cfg.notch_hz < nyq:
                raise ValueError(f"[emg] notch_hz = {cfg.notch_hz}: expected 0 (off) or "
                                 f"0 < f < {nyq} Hz")
            pre = butter_sos(4, [lo, hi], "bandpass", self.rate_hz)
            if cfg.notch_hz:
                pre = np.vstack([pre, notch_sos(cfg.notch_hz, cfg.notch_q, self.rate_hz)])
            post = butter_sos(2, cfg.lowpass_hz, "lowpass", self.rate_hz)
            #: per channel: band-pass (+ notch) → |·| → low-pass, one chain with its state
            self.channels = (SosChain([pre, post], rectify=True),
                             SosChain([pre, post], rectify=True))
        else:
            self.channels = (SosChain([None]), SosChain([None]))

    def reset(self) -> None:
        for c in self.channels:
            c.reset()

    def step(self, flexor: float, extensor: float) -> tuple[float, float]:
        """One tick of both channels (plain floats in, plain floats out)."""
        return self.channels[0].step(flexor), self.channels[1].step(extensor)

    def process(self, block: np.ndarray) -> np.ndarray:
        """Envelopes of an ``(n, 2)`` block of raw sEMG, carrying the state across calls."""
        x = np.asarray(block, dtype=float)
        if x.ndim != 2 or x.shape[1] != 2:
            raise ValueError(f"expected an (n, 2) block (flexor, extensor), got shape {x.shape}")
        if not self.enabled:
            return x.copy()
        out = np.empty_like(x)
        for ch in (0, 1):
            out[:, ch] = self.channels[ch].process(x[:, ch])
        return out
