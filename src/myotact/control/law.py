"""Normalisation (SYSTEM.md §3.2) and the proportional myoelectric control law (eqs. 1–2)."""
from __future__ import annotations

from myotact.control.calibration import Calibration

__all__ = ["Normaliser", "ProportionalLaw", "MotorAdapter"]


class Normaliser:
    """``S = clip((env + offset − lower) / (upper − lower), 0, 1)`` for both channels.

    Stateless apart from the calibration it holds; ``set_calibration`` swaps it atomically.
    """

    __slots__ = ("calibration", "_of", "_lf", "_sf", "_ox", "_lx", "_sx")

    def __init__(self, calibration: Calibration):
        self.set_calibration(calibration)

    def set_calibration(self, c: Calibration) -> None:
        self.calibration = c
        self._of, self._lf, self._sf = c.offset_flexor, c.lower_flexor, c.upper_flexor - c.lower_flexor
        self._ox, self._lx, self._sx = (c.offset_extensor, c.lower_extensor,
                                        c.upper_extensor - c.lower_extensor)

    def step(self, env_flexor: float, env_extensor: float) -> tuple[float, float]:
        s_f = (env_flexor + self._of - self._lf) / self._sf
        s_x = (env_extensor + self._ox - self._lx) / self._sx
        s_f = 0.0 if s_f < 0.0 else (1.0 if s_f > 1.0 else s_f)
        s_x = 0.0 if s_x < 0.0 else (1.0 if s_x > 1.0 else s_x)
        return s_f, s_x


class ProportionalLaw:
    """Eqs. 1–2: ``u_c = S_f if S_f − S_x > 0 else 0``; ``u_o = S_x if S_x − S_f > 0 else 0``."""

    __slots__ = ()

    @staticmethod
    def step(s_flexor: float, s_extensor: float) -> tuple[float, float]:
        d = s_flexor - s_extensor
        if d > 0.0:
            return s_flexor, 0.0
        if d < 0.0:
            return 0.0, s_extensor
        return 0.0, 0.0


class MotorAdapter:
    """§3.3: the net command ``motor`` (−1..1) as the hand motor's signed drive voltage.

    The paper normalises each command "between the minimum and maximum voltages for the
    Ottobock hand's motor": a non-zero command ``m`` drives ``sign(m)·(v_min + (v_max − v_min)·|m|)``
    volts, 0 drives 0 V. A device for real hardware uses it; the bench takes ``motor`` itself.
    (No config keys: the voltages are the hand's, given by the device that drives it.)
    """

    __slots__ = ("v_min", "v_max")

    def __init__(self, v_min: float, v_max: float):
        if not (0.0 <= v_min < v_max):
            raise ValueError(f"motor voltages v_min = {v_min!r}, v_max = {v_max!r}: expected "
                             "0 ≤ v_min < v_max")
        self.v_min = float(v_min)
        self.v_max = float(v_max)

    def volts(self, motor: float) -> float:
        if not -1.0 <= motor <= 1.0:          # NaN included: the safe state
            if motor != motor:
                return 0.0
            motor = 1.0 if motor > 0 else -1.0
        if motor > 0.0:
            return self.v_min + (self.v_max - self.v_min) * motor
        if motor < 0.0:
            return -(self.v_min - (self.v_max - self.v_min) * motor)
        return 0.0
