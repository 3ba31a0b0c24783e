"""Contact-location decoding (SYSTEM.md §3.4, §9 step 2): side and X from the strip voltage."""
from __future__ import annotations

from myotact.config import ContactConfig
from myotact.signals import ContactSide

__all__ = ["ContactDecoder"]

_NONE, _PALMAR, _DORSAL = int(ContactSide.NONE), int(ContactSide.PALMAR), int(ContactSide.DORSAL)


class ContactDecoder:
    """``v ≥ threshold_v`` → contact; ``s = clip((v − v_lo)/(v_hi − v_lo), 0, 1)``;
    palmar iff ``s < s_tip`` with ``X = s/s_tip``, else dorsal with ``X = (1 − s)/(1 − s_tip)``;
    no contact: side none, ``X = 0``. Stateless."""

    __slots__ = ("_thr", "_lo", "_span", "_tip", "_dspan")

    def __init__(self, cfg: ContactConfig):
        self._thr = cfg.threshold_v
        self._lo = cfg.v_lo
        self._span = cfg.v_hi - cfg.v_lo
        self._tip = cfg.s_tip
        self._dspan = 1.0 - cfg.s_tip

    def step(self, v: float) -> tuple[int, float]:
        if not v >= self._thr:
            return _NONE, 0.0
        s = (v - self._lo) / self._span
        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
        if s < self._tip:
            return _PALMAR, s / self._tip
        return _DORSAL, (1.0 - s) / self._dspan
