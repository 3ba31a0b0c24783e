"""The vibrotactile command of contact location (SYSTEM.md §3.5, eq. 3; §9 step 4).

Per tick: no contact → (0, 0, 0); dorsal → amp ``A·sqrt(1 − X)``, ``carrier_hz``, env 1;
palmar → amp ``A·sqrt(1 − X)``, env ``|sin(2π·pulse_hz·t_p)|`` with ``t_p`` the time since the
palmar onset (0 in the onset tick), hz = ``carrier_hz`` or, during a grasp,
``max(grasp_hz, carrier_hz − (carrier_hz − grasp_hz)·t_g/sweep_s)``, ``t_g`` since grasp onset.

Times are counted in ticks (``t = n·dt``), not read from the frames' clocks, so that the
command is deterministic and a jittery clock cannot distort the envelope or the sweep.
The current waveform itself is rendered by :class:`~myotact.control.synth.TactorSynth`.
"""
from __future__ import annotations

import math

from myotact.config import FeedbackConfig
from myotact.signals import TICK_S, ContactSide

__all__ = ["TactorCommand"]

_PALMAR, _DORSAL = int(ContactSide.PALMAR), int(ContactSide.DORSAL)


class TactorCommand:
    """Eq. 3 as a per-tick command ``(amp_a, hz, env)``; state: the palmar-onset tick count."""

    __slots__ = ("_a", "_carrier", "_grasp_hz", "_slope", "_w", "_dt", "_palmar_ticks")

    def __init__(self, cfg: FeedbackConfig, dt: float = TICK_S):
        self._a = cfg.amplitude_a
        self._carrier = cfg.carrier_hz
        self._grasp_hz = cfg.grasp_hz
        self._slope = (cfg.carrier_hz - cfg.grasp_hz) / cfg.sweep_s   # Hz per s
        self._w = 2.0 * math.pi * cfg.pulse_hz
        self._dt = dt
        self._palmar_ticks = -1          # -1: not in a palmar contact

    def reset(self) -> None:
        self._palmar_ticks = -1

    def step(self, side: int, x: float, grasp: bool, grasp_ticks: int) -> tuple[float, float, float]:
        if side == _PALMAR:
            n = self._palmar_ticks + 1
            self._palmar_ticks = n
            amp = self._a * math.sqrt(1.0 - x)
            env = abs(math.sin(self._w * (n * self._dt)))
            if grasp:
                hz = self._carrier - self._slope * (grasp_ticks * self._dt)
                if hz < self._grasp_hz:
                    hz = self._grasp_hz
            else:
                hz = self._carrier
            return amp, hz, env
        self._palmar_ticks = -1
        if side == _DORSAL:
            return self._a * math.sqrt(1.0 - x), self._carrier, 1.0
        return 0.0, 0.0, 0.0
