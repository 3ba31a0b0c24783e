"""Suggested reflex thresholds (p_g, K, q_fs, p_ss) from recorded pressure — the heuristic.

The paper's values were "heuristically determined"; this makes the heuristic explicit and
repeatable. From one or more recorded segments of thumb pressure (V, 1 kHz; one per trial) and,
if recorded, the opening command ``u_open``:

1. **noise** ``σ_n`` = 1.4826·MAD(Δp)/√2 of the raw pressure's first difference (robust to the
   few large changes); **baseline** ``p_0`` = the 5th percentile of the pressure.
2. **contact samples**: ``p > p_0 + max(10·σ_n, 0.05 V)``; none → :class:`SuggestError`.
   **hold level** ``p_hold`` = the median of the contact samples.
3. ``p_g = p_0 + 0.5·(p_hold − p_0)``, and at least ``p_0 + 10·σ_n``: a grasp is declared half
   way up to the typical holding pressure, clear of the noise.
4. ``K = 1 / p_hold``: at the typical holding pressure the over-grasp reflex has slowed closing
   to 1/e (37 %); at twice the hold level to 14 %.
5. **hold ticks**: ``p ≥ p_g`` and not opening (``u_open ≤ 0``), as the detector's arming.
   ``q_fs = min(−8·σ_d, −(p_hold − p_0)/1 s)`` with σ_d the steady-hold σ of ``dp_f/dt`` over
   the hold ticks (``p_f`` low-passed as the controller does, ``pressure.lowpass_hz``): eight
   standard deviations below the derivative's noise, and no slower than losing the whole hold
   level in one second. σ of the steady part = the 25th percentile of |x| ÷ 0.3186 (its value
   for zero-mean Gaussian noise), robust even when most hold ticks are in transitions.
6. ``p_ss = −max(6·σ_w, 0.1·(p_hold − p_0))`` with σ_w the steady-hold σ of
   ``p_f[k] − p_f[k − W]`` over the hold ticks (W = ``reflex.slow_window_s``): beyond the slow
   wander of a steady hold, and at least a 10 % sag of the hold level.

Each value is clipped into its config key's allowed range. :func:`suggest_reflex` also counts
the fast and slow slips that the suggested values detect on the recording (with
:func:`~myotact.control.reflex.detect_slips`), so the user can judge them.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from myotact.config import Config, ReflexConfig
from myotact.control.pressure import PressureFilter, hold_last_good
from myotact.control.reflex import detect_slips, ticks
from myotact.signals import TICK_S

__all__ = ["ReflexSuggestion", "SuggestError", "suggest_reflex"]

_MAD = 1.4826


class SuggestError(ValueError):
    """The recording cannot support a suggestion (no grasp, too short, ...)."""


@dataclass(frozen=True)
class ReflexSuggestion:
    p_grasp_v: float
    k_per_v: float
    q_fast_v_per_s: float
    p_slow_v: float
    # the statistics they came from
    noise_v: float
    baseline_v: float
    hold_v: float
    derivative_sigma_v_per_s: float
    window_sigma_v: float
    hold_ticks: int
    ticks: int
    fast_slips: int
    slow_slips: int

    def as_config_section(self) -> dict[str, float]:
        """The ``[reflex]`` values, for ``cfg.replace(reflex=...)``."""
        return {"p_grasp_v": self.p_grasp_v, "k_per_v": self.k_per_v,
                "q_fast_v_per_s": self.q_fast_v_per_s, "p_slow_v": self.p_slow_v}


def _mad(x: np.ndarray) -> float:
    if x.size == 0:
        return 0.0
    return float(_MAD * np.median(np.abs(x - np.median(x))))


def _low_quartile_sigma(x: np.ndarray) -> float:
    """σ of the steady part: the 25th percentile of |x| ÷ 0.3186 (its value for a zero-mean
    Gaussian) — robust even when most of the samples are in transitions (grasps, slips)."""
    if x.size == 0:
        return 0.0
    return float(np.percentile(np.abs(x), 25) / 0.31864)


def _clip_to_key(name: str, value: float) -> float:
    f = next(f for f in fields(ReflexConfig) if f.name == name)
    lo, hi = f.metadata["lo"], f.metadata["hi"]
    span = 1e-6 * max(1.0, abs(value))
    if lo is not None and value <= lo:
        value = lo + span if f.metadata["lo_open"] else lo
    if hi is not None and value >= hi:
        value = hi - span if f.metadata["hi_open"] else hi
    return float(value)


def suggest_reflex(pressure_segments, config: Config | None = None, *, u_open_segments=None,
                   dt: float = TICK_S) -> ReflexSuggestion:
    """Suggest ``p_grasp_v``, ``k_per_v``, ``q_fast_v_per_s``, ``p_slow_v`` (module docstring).

    ``pressure_segments``: one array or a list of arrays (e.g. one per trial), V at 1/dt Hz.
    ``u_open_segments``: the matching opening commands, or None.
    """
    cfg = config or Config.default()
    segs = [pressure_segments] if isinstance(pressure_segments, np.ndarray) else \
        list(pressure_segments)
    segs = [hold_last_good(np.asarray(s, dtype=float).ravel()) for s in segs]
    if u_open_segments is None:
        uos = [np.zeros(s.size) for s in segs]
    else:
        uos = [u_open_segments] if isinstance(u_open_segments, np.ndarray) else \
            list(u_open_segments)
        uos = [np.nan_to_num(np.asarray(u, dtype=float).ravel()) for u in uos]
        if len(uos) != len(segs) or any(u.size != s.size for u, s in zip(uos, segs)):
            raise SuggestError("u_open segments do not match the pressure segments in length")
    n = sum(s.size for s in segs)
    w = max(1, ticks(cfg.reflex.slow_window_s, dt))
    if n < 2 * w:
        raise SuggestError(f"recording of {n} samples is too short: expected at least {2 * w} "
                           f"(two slow-slip windows of {cfg.reflex.slow_window_s} s)")
    p_all = np.concatenate(segs)
    diffs = np.concatenate([np.diff(s) for s in segs if s.size > 1])
    noise = _mad(diffs) / np.sqrt(2.0)
    p0 = float(np.percentile(p_all, 5))
    contact = p_all[p_all > p0 + max(10.0 * noise, 0.05)]
    if contact.size < w:
        raise SuggestError(f"no grasp in the recording: fewer than {w} samples of pressure above "
                           f"the baseline {p0:.3g} V + max(10 noise, 0.05 V); record a grasp")
    p_hold = float(np.median(contact))
    p_g = max(p0 + 0.5 * (p_hold - p0), p0 + 10.0 * noise)
    p_g = _clip_to_key("p_grasp_v", p_g)
    k = _clip_to_key("k_per_v", 1.0 / p_hold)

    d_hold, w_hold, n_hold = [], [], 0
    for s, uo in zip(segs, uos):
        pf = PressureFilter(cfg.pressure, 1.0 / dt).process(s)
        hold = (s >= p_g) & ~(uo > 0.0)
        n_hold += int(hold.sum())
        if s.size > 1:
            d_hold.append((np.diff(pf) / dt)[hold[1:]])
        if s.size > w:
            w_hold.append((pf[w:] - pf[:-w])[hold[w:]])
    d_hold = np.concatenate(d_hold) if d_hold else np.zeros(0)
    w_hold = np.concatenate(w_hold) if w_hold else np.zeros(0)
    if d_hold.size < w:
        raise SuggestError(f"only {d_hold.size} held-grasp samples (p ≥ {p_g:.3g} V, not "
                           f"opening): expected at least {w}")
    sigma_d = _low_quartile_sigma(d_hold)
    sigma_w = _low_quartile_sigma(w_hold)
    q = _clip_to_key("q_fast_v_per_s", min(-8.0 * sigma_d, -(p_hold - p0) / 1.0))
    pss = _clip_to_key("p_slow_v", -max(6.0 * sigma_w, 0.1 * (p_hold - p0)))
    sug_cfg = cfg.replace(reflex={"p_grasp_v": p_g, "k_per_v": k, "q_fast_v_per_s": q,
                                  "p_slow_v": pss})
    n_fast = n_slow = 0
    for s, uo in zip(segs, uos):
        ev = detect_slips(s, sug_cfg, u_open=uo, dt=dt)
        n_fast += ev.fast.size
        n_slow += ev.slow.size
    return ReflexSuggestion(p_g, k, q, pss, float(noise), p0, p_hold, sigma_d, sigma_w, n_hold,
                            n, n_fast, n_slow)
