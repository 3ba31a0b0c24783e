"""Models of the fabric sensors and the acquisition (SYSTEM.md §3.4), pure functions of force.

* Thumb pressure sensor: a piezoresistive fabric resistor in a divider with ``R_ref``::

      R_s(F) = min(R_open, R_1N · (F / 1 N)^(−alpha))
      pressure = V_supply · R_ref / (R_ref + R_s(F))

  With the defaults (5 V, 1 kΩ, 1 MΩ, 10 kΩ, alpha 1): 1 N → 0.45 V, 2.5 N → 1.0 V,
  10 N → 2.5 V, 100 N → 4.55 V; no load → 5 mV.
* Contact-location strip: strip coordinate ``s`` in 0..1 (palmar proximal end 0, fingertip
  ``s_tip``, dorsal proximal end 1) reads ``V = v_lo + s·(v_hi − v_lo)``; no contact → 0 V.
  Several contacts read as their force-weighted mean ``s``.
* ADC: ``bits`` over ``[lo_v, hi_v]``, round to the nearest code, clip to the range.

Every function takes scalars or numpy arrays.
"""
from __future__ import annotations

import numpy as np

__all__ = ["divider_volts", "force_from_volts", "strip_s", "strip_volts", "adc_quantise"]


def divider_volts(force_n, *, supply_v: float = 5.0, r_ref_ohm: float = 1000.0,
                  r_open_ohm: float = 1e6, r_1n_ohm: float = 1e4, alpha: float = 1.0):
    """Voltage across R_ref for a normal force ``force_n`` (N) on the pressure sensor."""
    f = np.maximum(np.asarray(force_n, dtype=float), 0.0)
    with np.errstate(divide="ignore"):
        r_s = np.minimum(r_open_ohm, r_1n_ohm * np.power(f, -alpha))
    out = supply_v * r_ref_ohm / (r_ref_ohm + r_s)
    return float(out) if np.ndim(out) == 0 else out


def force_from_volts(volts, *, supply_v: float = 5.0, r_ref_ohm: float = 1000.0,
                     r_open_ohm: float = 1e6, r_1n_ohm: float = 1e4, alpha: float = 1.0):
    """Inverse of :func:`divider_volts` (0 N at or below the open-circuit voltage)."""
    v = np.asarray(volts, dtype=float)
    v_open = supply_v * r_ref_ohm / (r_ref_ohm + r_open_ohm)
    vv = np.clip(v, v_open, supply_v * (1 - 1e-12))
    r_s = r_ref_ohm * (supply_v / vv - 1.0)
    f = np.where(v <= v_open, 0.0, np.power(r_s / r_1n_ohm, -1.0 / alpha))
    return float(f) if np.ndim(f) == 0 else f


def strip_s(side, x, s_tip: float):
    """Strip coordinate of a contact at ``x`` (0 proximal .. 1 distal) on ``side``.

    ``side`` is ``"palmar"`` or ``"dorsal"`` (or 1 / 2 as in :class:`~myotact.signals.ContactSide`).
    """
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    palmar = (np.asarray(side) == "palmar") | (np.asarray(side) == 1)
    out = np.where(palmar, x * s_tip, 1.0 - x * (1.0 - s_tip))
    return float(out) if np.ndim(out) == 0 else out


def strip_volts(s, *, v_lo: float, v_hi: float):
    """Voltage of the strip touched at coordinate ``s`` (NaN = no contact → 0 V)."""
    s = np.asarray(s, dtype=float)
    out = np.where(np.isnan(s), 0.0, v_lo + np.clip(s, 0.0, 1.0) * (v_hi - v_lo))
    return float(out) if np.ndim(out) == 0 else out


def adc_quantise(volts, *, bits: int = 12, lo_v: float = 0.0, hi_v: float = 5.0):
    """What an ADC of ``bits`` over ``[lo_v, hi_v]`` reads for ``volts`` (bits 0: clip only)."""
    v = np.clip(np.asarray(volts, dtype=float), lo_v, hi_v)
    if bits > 0:
        step = (hi_v - lo_v) / ((1 << bits) - 1)
        v = lo_v + np.round((v - lo_v) / step) * step
    return float(v) if np.ndim(v) == 0 else v
