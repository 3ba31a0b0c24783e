"""The tactor current synthesiser (SYSTEM.md §3.5): renders ``tactor_current`` (A) from the
per-tick command ``(amp, hz, env)`` at any sample rate (default ``feedback.render_hz`` = 8 kHz).

- Integrated phase: ``φ += 2π·f·dt_r`` per rendered sample, carried across ticks and across
  changes of frequency, so a sweep has the instantaneous frequency it is commanded (a sweep
  written as ``sin(2π f(t) t)`` would not). The command is held for the ``render_hz/1000``
  samples of its tick (zero-order hold of amp, hz and env).
- Peak clamp: every sample is clipped to ``±peak_limit_a``.
- RMS limit: the running rms over any window of ``rms_window_s`` (N samples) of the *emitted*
  current never exceeds ``rms_limit_a``. Per tick, with E the energy (Σ i²) of the last N − 1
  emitted samples and B the energy of the tick's block after the peak clamp, the block is
  scaled by ``g = min(1, sqrt(max(0, L²·N − E) / B))``. As every window ending inside the block
  holds at most those N − 1 past samples plus part of the block, no window exceeds the limit.
  The effect is a gain that drops only when the budget is used up — a duty-cycle limit: a
  continuous 0.5 A-peak 250 Hz vibration (0.354 A rms) plays at full strength until the window's
  energy budget is spent and is then attenuated so that it sustains ``rms_limit_a`` (brief
  contact cues, the normal use, pass unchanged). ``limited`` counts attenuated blocks.
"""
from __future__ import annotations

import math

import numpy as np

from myotact.config import Config
from myotact.signals import RATE_HZ

__all__ = ["TactorSynth"]


class TactorSynth:
    """Stateful renderer: ``render_tick(amp, hz, env) -> ndarray`` of one tick's samples."""

    def __init__(self, config: Config | None = None, *, render_hz: float | None = None,
                 tick_hz: float = RATE_HZ):
        fb = (config or Config.default()).feedback
        self.render_hz = float(render_hz if render_hz is not None else fb.render_hz)
        ratio = self.render_hz / tick_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"render_hz = {self.render_hz}: expected a whole multiple of the "
                             f"tick rate {tick_hz} Hz")
        self.samples_per_tick = int(round(ratio))
        self.peak_limit_a = float(fb.peak_limit_a)
        self.rms_limit_a = float(fb.rms_limit_a)
        self.window_n = max(1, int(round(fb.rms_window_s * self.render_hz)))
        self._dt = 1.0 / self.render_hz
        self._k = np.arange(1, self.samples_per_tick + 1, dtype=float)
        self.reset()

    def reset(self) -> None:
        self.phase = 0.0
        self._sq = np.zeros(self.window_n)        # squared emitted samples, ring buffer
        self._pos = 0                             # next write position in the ring
        self._energy = 0.0                        # Σ of the ring
        self._since_exact = 0
        self.limited = 0

    def render_tick(self, amp: float, hz: float, env: float) -> np.ndarray:
        """The current samples (A) of one tick of command ``(amp A, hz Hz, env 0..1)``."""
        n = self.samples_per_tick
        a = amp * env
        if not (math.isfinite(a) and math.isfinite(hz)) or hz < 0.0:
            a, hz = 0.0, 0.0                      # a broken command renders silence
        dphi = 2.0 * math.pi * hz * self._dt
        phases = self.phase + dphi * self._k      # φ after each sample's increment
        self.phase = float(math.fmod(phases[-1], 2.0 * math.pi))
        i = a * np.sin(phases - dphi)             # sample j uses φ before its increment
        np.clip(i, -self.peak_limit_a, self.peak_limit_a, out=i)
        sq = i * i
        block = float(sq.sum())
        if block > 0.0:
            # energy of the last N − 1 emitted samples
            past = self._energy - self._sq[self._pos] if self.window_n > 1 else 0.0
            budget = self.rms_limit_a ** 2 * self.window_n - max(past, 0.0)
            if block > budget:
                g = math.sqrt(max(budget, 0.0) / block)
                i *= g
                sq *= g * g
                self.limited += 1
        self._push(sq)
        return i

    def render(self, amp, hz, env) -> np.ndarray:
        """Render whole arrays of per-tick commands; ``len(amp) * samples_per_tick`` samples."""
        amp = np.asarray(amp, float).ravel()
        hz = np.asarray(hz, float).ravel()
        env = np.asarray(env, float).ravel()
        if not amp.size == hz.size == env.size:
            raise ValueError(f"amp, hz, env lengths {amp.size}, {hz.size}, {env.size}: "
                             "expected equal")
        out = np.empty(amp.size * self.samples_per_tick)
        n = self.samples_per_tick
        for j, (a, f, e) in enumerate(zip(amp.tolist(), hz.tolist(), env.tolist())):
            out[j * n:(j + 1) * n] = self.render_tick(a, f, e)
        return out

    def _push(self, sq: np.ndarray) -> None:
        n, pos = self.window_n, self._pos
        m = sq.size
        if m >= n:
            self._sq[:] = sq[-n:]
            self._pos = 0
        else:
            end = pos + m
            if end <= n:
                self._energy -= float(self._sq[pos:end].sum())
                self._sq[pos:end] = sq
            else:
                k = n - pos
                self._energy -= float(self._sq[pos:].sum() + self._sq[:m - k].sum())
                self._sq[pos:] = sq[:k]
                self._sq[:m - k] = sq[k:]
            self._energy += float(sq.sum())
            self._pos = end % n
        self._since_exact += m
        if m >= n or self._since_exact >= n:      # bound the running sum's rounding drift
            self._energy = float(self._sq.sum())
            self._since_exact = 0
