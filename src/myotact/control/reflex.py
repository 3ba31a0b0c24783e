"""Reflexes (SYSTEM.md §3.6, eqs. 4–6; §9 steps 5–7) and the ONE slip-detection core.

Slip detection has one core used both online (tick by tick, in :class:`SlipDetector`, inside
the :class:`~myotact.control.controller.Controller`) and offline (:func:`detect_slips`,
vectorised over a whole recording):

- the candidate predicates :func:`fast_candidate` and :func:`slow_candidate` are written once
  and evaluated on floats (online) or on whole arrays (offline);
- :class:`SlipCore` is the small state machine of arming (a grasp arms, the user's opening
  command disarms), the first-tick rule, the refractory period and the fast-over-slow priority.
  Online it sees every tick; offline it sees only the ticks at which something can happen (the
  changes of the arming input and the candidate ticks), which gives the same state at every
  tick because the machine does nothing on the other ticks.

Fault ticks (NaN/missing input): the pressure is held at its last good value (0 before the
first), so the low-pass and the slow-slip window keep running on it, and the opening command
counts as 0 (the command actually issued in a fault tick is 0). :func:`detect_slips` does the
same with NaN pressure samples, and with NaN or recorded-zero ``u_open``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from myotact.config import Config, ReflexConfig
from myotact.control.pressure import PressureFilter, hold_last_good
from myotact.signals import TICK_S

__all__ = ["fast_candidate", "slow_candidate", "SlipCore", "SlipDetector", "SlipEvents",
           "detect_slips", "ReflexPulse", "OverGrasp", "NO_SLIP", "FAST_SLIP", "SLOW_SLIP"]

NO_SLIP, FAST_SLIP, SLOW_SLIP = 0, 1, 2
_NEVER = -(1 << 62)


def fast_candidate(d1, dt: float, q_fast_v_per_s: float):
    """Eq. 5: ``(p_f[k] − p_f[k−1]) / dt ≤ q_fs``; ``d1`` a float or an array of differences."""
    return d1 / dt <= q_fast_v_per_s


def slow_candidate(dw, p_slow_v: float):
    """Eq. 6: ``p_f[k] − p_f[k−W] < p_ss``; ``dw`` a float or an array of differences."""
    return dw < p_slow_v


def ticks(seconds: float, dt: float) -> int:
    return int(round(seconds / dt))


class SlipCore:
    """Arming, first tick, refractory period and fast-over-slow priority (§9 steps 5–6)."""

    __slots__ = ("refractory_ticks", "armed", "last")

    def __init__(self, refractory_ticks: int):
        self.refractory_ticks = int(refractory_ticks)
        self.reset()

    def reset(self) -> None:
        self.armed = False
        self.last = _NEVER

    def arm(self, grasp: bool, opening: bool) -> None:
        """The opening command disarms; otherwise a grasp arms; armed stays until disarmed."""
        if opening:
            self.armed = False
        elif grasp:
            self.armed = True

    def decide(self, k: int, fast: bool, slow: bool) -> int:
        """The detection of tick ``k`` (after this tick's :meth:`arm`): 0, FAST_SLIP, SLOW_SLIP."""
        if not self.armed or k < 1 or k - self.last < self.refractory_ticks:
            return NO_SLIP
        if fast:
            self.last = k
            return FAST_SLIP
        if slow:
            self.last = k
            return SLOW_SLIP
        return NO_SLIP


class SlipDetector:
    """Online slip detection on the low-passed pressure, one tick at a time."""

    __slots__ = ("core", "_dt", "_q", "_pss", "_w", "_ring", "_prev", "k")

    def __init__(self, cfg: ReflexConfig, dt: float = TICK_S):
        self.core = SlipCore(ticks(cfg.refractory_s, dt))
        self._dt = dt
        self._q = cfg.q_fast_v_per_s
        self._pss = cfg.p_slow_v
        self._w = max(1, ticks(cfg.slow_window_s, dt))
        self._ring = [0.0] * self._w
        self.reset()

    def reset(self) -> None:
        self.core.reset()
        for i in range(self._w):
            self._ring[i] = 0.0
        self._prev = 0.0
        self.k = 0

    def step(self, p_f: float, grasp: bool, opening: bool) -> int:
        k = self.k
        self.k = k + 1
        i = k % self._w
        old = self._ring[i]          # p_f[k − W] once k ≥ W
        self._ring[i] = p_f
        prev = self._prev
        self._prev = p_f
        core = self.core
        core.arm(grasp, opening)
        if not core.armed:
            return NO_SLIP
        fast = k >= 1 and fast_candidate(p_f - prev, self._dt, self._q)
        slow = k >= self._w and slow_candidate(p_f - old, self._pss)
        return core.decide(k, fast, slow)


@dataclass(frozen=True)
class SlipEvents:
    """Tick indices of the detected slips (each in the tick of its detection)."""

    fast: np.ndarray
    slow: np.ndarray


def detect_slips(pressure, config: Config | None = None, *, u_open=None,
                 dt: float = TICK_S) -> SlipEvents:
    """Offline (vectorised) slip detection on a whole pressure signal (V), one tick per sample.

    Gives exactly the detections of the online :class:`~myotact.control.controller.Controller`
    fed the same pressure (in either condition): arming by ``pressure ≥ p_grasp_v`` and the
    opening command ``u_open > 0`` (recorded ``u_open``; ``None`` = never opening). NaN pressure
    samples are held at the last good value and NaN ``u_open`` counts as 0, as online.
    """
    cfg = config or Config.default()
    rc: ReflexConfig = cfg.reflex
    p = hold_last_good(np.asarray(pressure, dtype=float).ravel())
    n = p.size
    if u_open is None:
        opening = np.zeros(n, dtype=bool)
    else:
        uo = np.asarray(u_open, dtype=float).ravel()
        if uo.size != n:
            raise ValueError(f"u_open has {uo.size} samples, pressure has {n}: expected the same")
        with np.errstate(invalid="ignore"):
            opening = uo > 0.0                      # NaN > 0 is False: counts as 0
    return _detect(p, p >= rc.p_grasp_v, opening, cfg, dt)


def _detect(p: np.ndarray, grasp: np.ndarray, opening: np.ndarray, cfg: Config,
            dt: float) -> SlipEvents:
    """The core of :func:`detect_slips` on clean pressure ``p`` with its arming inputs (the
    grasp and the opening command per tick); ``benchmarks/fast_slip_arming_whatif.py`` feeds
    it another grasp signal."""
    rc: ReflexConfig = cfg.reflex
    n = p.size
    pf = PressureFilter(cfg.pressure, 1.0 / dt).process(p)
    w = max(1, ticks(rc.slow_window_s, dt))

    fast = np.zeros(n, dtype=bool)
    slow = np.zeros(n, dtype=bool)
    if n > 1:
        fast[1:] = fast_candidate(pf[1:] - pf[:-1], dt, rc.q_fast_v_per_s)
    if n > w:
        slow[w:] = slow_candidate(pf[w:] - pf[:-w], rc.p_slow_v)
    cand = fast | slow
    if n:
        cand[0] = False

    # Ticks where the arming input changes: ev = 0 opening, 1 grasp (not opening), -1 neither.
    ev = np.where(opening, 0, np.where(grasp, 1, -1))
    idx = np.flatnonzero(ev >= 0)
    vals = ev[idx]
    keep = np.ones(idx.size, dtype=bool)
    keep[1:] = vals[1:] != vals[:-1]
    change = idx[keep]

    core = SlipCore(ticks(rc.refractory_s, dt))
    ticks_ = np.union1d(change, np.flatnonzero(cand))
    is_change = np.zeros(n, dtype=bool)
    is_change[change] = True
    fast_out: list[int] = []
    slow_out: list[int] = []
    for k in ticks_.tolist():
        if is_change[k]:
            core.arm(bool(grasp[k]), bool(opening[k]))
        if cand[k]:
            kind = core.decide(k, bool(fast[k]), bool(slow[k]))
            if kind == FAST_SLIP:
                fast_out.append(k)
            elif kind == SLOW_SLIP:
                slow_out.append(k)
    return SlipEvents(np.asarray(fast_out, dtype=np.int64), np.asarray(slow_out, dtype=np.int64))


class ReflexPulse:
    """The anti-slip closing pulse: ``u_c = 1, u_o = 0`` for ``n`` ticks from the detecting tick."""

    __slots__ = ("fast_ticks", "slow_ticks", "remaining")

    def __init__(self, cfg: ReflexConfig, dt: float = TICK_S):
        self.fast_ticks = ticks(cfg.fast_pulse_s, dt)
        self.slow_ticks = ticks(cfg.slow_pulse_s, dt)
        self.remaining = 0

    def reset(self) -> None:
        self.remaining = 0

    def start(self, kind: int) -> None:
        self.remaining = self.fast_ticks if kind == FAST_SLIP else self.slow_ticks

    def cancel(self) -> None:
        self.remaining = 0

    def take(self) -> bool:
        """True if this tick is inside a pulse (and consumes it)."""
        if self.remaining > 0:
            self.remaining -= 1
            return True
        return False


class OverGrasp:
    """Eq. 4: ``u_c ← u_c · exp(−K·p)`` while ``p ≥ p_g`` with palmar contact."""

    __slots__ = ("k_per_v",)

    def __init__(self, cfg: ReflexConfig):
        self.k_per_v = cfg.k_per_v

    def step(self, u_c: float, p: float) -> float:
        return u_c * math.exp(-self.k_per_v * p)
