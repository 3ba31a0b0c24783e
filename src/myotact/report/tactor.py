"""The C2 tactor current of a recorded trial, rendered from its per-tick command.

The recording holds the vibrotactile *command* of each 1 ms tick (``tactor_amp`` A,
``tactor_hz`` Hz, ``tactor_env`` 0..1). The report draws the current waveform
``I = env · amp · sin(φ)`` as the paper's Fig. 3 does, rendered at ``rate_hz`` (default 8 kHz:
32 samples per 250 Hz cycle) with the phase integrated sample by sample, ``φ += 2π f dt``
(SYSTEM.md §3.5: ``sin(2π f(t) t)`` has the wrong instantaneous frequency during the sweep).

When the control package's synthesiser (``myotact.control.TactorSynth``) is available it is used,
so the figure shows what the amplifier is driven with; otherwise the same equation is rendered
here (:func:`render_integrated_phase`).
"""
from __future__ import annotations

import numpy as np

DEFAULT_RATE_HZ = 8000.0


def render_integrated_phase(t_tick: np.ndarray, amp_a: np.ndarray, hz: np.ndarray,
                            env: np.ndarray, rate_hz: float = DEFAULT_RATE_HZ
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Render the current waveform from per-tick commands (zero-order hold within each tick).

    Returns ``(t, current_a)`` sampled at ``rate_hz``. The phase restarts at 0 in the first tick
    of every burst (after a tick with zero amplitude), as a tactor driven from silence does.
    """
    t_tick = np.asarray(t_tick, dtype=float)
    n = t_tick.shape[0]
    if n == 0:
        return np.zeros(0), np.zeros(0)
    if rate_hz <= 0 or not np.isfinite(rate_hz):
        raise ValueError(f"rate_hz = {rate_hz!r}, expected a positive finite number")
    tick_s = float(np.median(np.diff(t_tick))) if n > 1 else 0.001
    sub = max(1, int(round(rate_hz * tick_s)))
    dt = tick_s / sub
    amp = np.nan_to_num(np.asarray(amp_a, dtype=float), nan=0.0)
    freq = np.nan_to_num(np.asarray(hz, dtype=float), nan=0.0)
    envelope = np.nan_to_num(np.asarray(env, dtype=float), nan=0.0)
    on = (amp > 0) & (envelope > 0) & (freq > 0)
    amp_s = np.repeat(amp * envelope * on, sub)
    f_s = np.repeat(np.where(on, freq, 0.0), sub)
    # phase increment per sample, reset at each burst onset
    dphi = 2.0 * np.pi * f_s * dt
    phi = np.cumsum(dphi) - dphi  # phase at the start of each sample: 0 in the very first
    starts = on & ~np.r_[False, on[:-1]]
    if starts.any():
        segment = np.cumsum(starts) - 1  # burst number of each tick (-1 before the first)
        start_phi = phi[np.flatnonzero(starts) * sub]
        offset = np.where(segment >= 0, start_phi[np.maximum(segment, 0)], 0.0)
        phi = phi - np.repeat(offset, sub)
    t = t_tick[0] + np.arange(n * sub) * dt
    return t, amp_s * np.sin(phi)


def render_current(t_tick: np.ndarray, amp_a: np.ndarray, hz: np.ndarray, env: np.ndarray,
                   rate_hz: float = DEFAULT_RATE_HZ, config=None
                   ) -> tuple[np.ndarray, np.ndarray, str]:
    """Render with the control package's synthesiser if this build has it, else here.

    ``config`` (a myotact Config, e.g. the session's) sets the synthesiser's safety limits.
    Returns ``(t, current_a, how)`` where ``how`` names the renderer used.
    """
    try:
        from myotact.control import TactorSynth
    except ImportError:
        TactorSynth = None
    if TactorSynth is not None:
        try:
            synth = TactorSynth(config, render_hz=rate_hz)
            current = np.asarray(synth.render(amp_a, hz, env), dtype=float)
        except (TypeError, ValueError, AttributeError):
            current = None
        if current is not None and current.size == synth.samples_per_tick * len(t_tick):
            t = t_tick[0] + np.arange(current.size) / float(rate_hz)
            return t, current, f"myotact.control.TactorSynth at {rate_hz / 1000:g} kHz"
    t, current = render_integrated_phase(t_tick, amp_a, hz, env, rate_hz)
    return t, current, f"integrated-phase rendering at {rate_hz / 1000:g} kHz"
