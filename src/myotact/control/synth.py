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
        """Render whole arrays of per-tick commands; ``len(amp) * samples_per_tick`` samples.

        The same numbers as :meth:`render_tick` tick after tick (to rounding), computed
        vectorised: the phase by a cumulative sum, and the rms limiter's gain by an O(1)-per-tick
        recursion over block energies, only from the first tick at which the limit engages.
        """
        amp = np.asarray(amp, float).ravel()
        hz = np.asarray(hz, float).ravel()
        env = np.asarray(env, float).ravel()
        if not amp.size == hz.size == env.size:
            raise ValueError(f"amp, hz, env lengths {amp.size}, {hz.size}, {env.size}: "
                             "expected equal")
        n, spt, big_n = amp.size, self.samples_per_tick, self.window_n
        if n == 0:
            return np.zeros(0)
        a = amp * env
        bad = ~(np.isfinite(a) & np.isfinite(hz)) | (hz < 0.0)
        a = np.where(bad, 0.0, a)
        hz = np.where(bad, 0.0, hz)
        two_pi = 2.0 * math.pi
        dphi = two_pi * hz * self._dt                         # per-sample increment, per tick
        start = np.empty(n)
        start[0] = self.phase
        np.cumsum(dphi[:-1] * spt, out=start[1:])
        start[1:] += self.phase
        np.fmod(start, two_pi, out=start)
        x = a[:, None] * np.sin(start[:, None] + dphi[:, None] * np.arange(spt))
        np.clip(x, -self.peak_limit_a, self.peak_limit_a, out=x)
        self.phase = float(math.fmod(start[-1] + dphi[-1] * spt, two_pi))
        sq = x * x

        # history: the last (q + 1) ticks' worth of emitted squared samples, tick-aligned
        q, r = divmod(big_n - 1, spt)
        h = q + 1
        ring = np.roll(self._sq, -self._pos)                 # chronological, oldest first
        hist = np.zeros(h * spt)
        m = min(ring.size, hist.size)
        hist[hist.size - m:] = ring[ring.size - m:]
        ext = np.vstack([hist.reshape(h, spt), sq])          # (h + n, spt)
        blk = ext.sum(axis=1)
        tail = ext[:, spt - r:].sum(axis=1) if r else np.zeros(h + n)
        limit = self.rms_limit_a ** 2 * big_n
        # with unit gains: energy of the N − 1 samples before each new tick
        csum = np.concatenate([[0.0], np.cumsum(blk)])
        kk = np.arange(h, h + n)
        past = csum[kk] - csum[kk - q] + tail[kk - q - 1]
        over = np.flatnonzero((blk[h:] > 0.0) & (blk[h:] > limit - np.maximum(past, 0.0)))
        gain = np.ones(h + n)
        if over.size:
            k0 = h + int(over[0])
            g2 = gain.tolist()                               # squared gains (1 so far)
            b = blk.tolist()
            t = tail.tolist()
            s = float(sum(b[k0 - q:k0]))                     # Σ g² B over the last q ticks
            for k in range(k0, h + n):
                bk = b[k]
                past_k = s + g2[k - q - 1] * t[k - q - 1]
                budget = limit - (past_k if past_k > 0.0 else 0.0)
                if bk > 0.0 and bk > budget:
                    g2[k] = (budget if budget > 0.0 else 0.0) / bk
                    self.limited += 1
                if q:
                    s += g2[k] * bk - g2[k - q] * b[k - q]
            gain = np.sqrt(np.asarray(g2))
            x *= gain[h:, None]
            sq *= (gain[h:] ** 2)[:, None]
        # the ring: the last N emitted squared samples
        allsq = np.concatenate([ring, sq.ravel()])[-big_n:]
        self._sq[:] = 0.0
        self._sq[big_n - allsq.size:] = allsq
        self._pos = 0
        self._energy = float(self._sq.sum())
        self._since_exact = 0
        return x.ravel()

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
