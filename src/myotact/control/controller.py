"""The composed per-tick controller (SYSTEM.md §3, §9 "Exact controller semantics").

    ctrl = Controller(config, "tactile")      # or "standard", or a Condition
    cmd = ctrl.step(frame)                    # SensorFrame -> CommandFrame, once per 1 ms tick

One tick k (dt = 1 ms), in this order:

1. envelope (if ``emg.envelope``), ``S_f``, ``S_x`` (§3.2), ``u_c``, ``u_o`` (eqs. 1–2);
2. contact side and X;  3. grasp ``p ≥ p_grasp_v`` and its onset;
4. tactor command (only with feedback: the ``tactile`` condition);
5. slip arming: ``u_o > 0`` disarms and cancels a running pulse, else a grasp arms;
6. slip detection (both conditions) on the low-passed pressure;
7. with reflexes (``tactile``): a detection starts a pulse ``u_c = 1, u_o = 0`` for
   ``fast_pulse_s``/``slow_pulse_s`` (ticks k … k+n−1); outside a pulse, during a grasp with
   palmar contact, ``u_c ← u_c·exp(−K·p)``;
8. ``motor = u_c − u_o``.

Fault (any input NaN, None, ±inf or beyond ±``INPUT_LIMIT_V``; a non-finite ``t``): the command of
the tick is the safe state —
``s``, ``u``, ``motor``, tactor all 0, contact none, ``fault = 1`` — and never an exception.
No block's state is poisoned: every input channel is replaced by its last good value (0 before
the first) for the state updates, so the filters, the slow-slip window, the grasp and contact
onsets keep running on held values, and the tick counter advances (a running reflex pulse keeps
counting its ticks; its command is 0 in the fault tick). The opening command counts as 0 in a
fault tick (it is what was issued), so arming behaves as :func:`detect_slips` on the recorded
``u_open``. A detection in a fault tick is still reported in ``fast_slip``/``slow_slip``.
"""
from __future__ import annotations

import numpy as np

from myotact.config import CONDITION_PRESETS, Condition, Config
from myotact.control.calibration import Calibration, rezero as _rezero
from myotact.control.contact import ContactDecoder
from myotact.control.envelope import EnvelopeFilter
from myotact.control.feedback import TactorCommand
from myotact.control.law import Normaliser, ProportionalLaw
from myotact.control.pressure import INPUT_LIMIT_V, GraspDetector, PressureFilter
from myotact.control.reflex import FAST_SLIP, SLOW_SLIP, OverGrasp, ReflexPulse, SlipDetector
from myotact.signals import TICK_S, CommandFrame, ContactSide, SensorFrame

__all__ = ["Controller", "resolve_condition", "INPUT_LIMIT_V"]

_PALMAR = int(ContactSide.PALMAR)

_NONE = int(ContactSide.NONE)


def _usable(x) -> bool:
    try:
        return -INPUT_LIMIT_V < x < INPUT_LIMIT_V
    except TypeError:
        return False


def resolve_condition(condition: str | Condition) -> Condition:
    """A :class:`Condition` from its name (``standard``, ``tactile``) or itself."""
    if isinstance(condition, Condition):
        return condition
    try:
        return CONDITION_PRESETS[condition]
    except KeyError:
        raise ValueError(f"condition {condition!r}: expected one of "
                         f"{', '.join(CONDITION_PRESETS)}") from None


class Controller:
    """The sensorimotor controller: one :class:`SensorFrame` in, one :class:`CommandFrame` out."""

    def __init__(self, config: Config | None = None, condition: str | Condition = "standard"):
        self.config = cfg = config or Config.default()
        self.condition = resolve_condition(condition)
        self.dt = TICK_S
        self.envelope = EnvelopeFilter(cfg)
        self.normaliser = Normaliser(Calibration.from_config(cfg.calibration))
        self.law = ProportionalLaw()
        self.contact = ContactDecoder(cfg.contact)
        self.pressure_filter = PressureFilter(cfg.pressure)
        self.grasp = GraspDetector(cfg.reflex.p_grasp_v)
        self.tactor = TactorCommand(cfg.feedback) if self.condition.feedback else None
        self.slip = SlipDetector(cfg.reflex)
        self.pulse = ReflexPulse(cfg.reflex) if self.condition.reflexes else None
        self.over_grasp = OverGrasp(cfg.reflex) if self.condition.reflexes else None
        self._bind()
        self.reset()

    _BOUND = ("_env_f", "_env_x", "_p_step", "_norm_step", "_law_step", "_contact_step",
              "_grasp_step", "_slip_step")

    def _bind(self) -> None:
        # per-tick functions of the blocks, bound once (their state stays in the blocks)
        ch = self.envelope.channels
        self._env_f = ch[0].step if self.envelope.enabled else None
        self._env_x = ch[1].step
        self._p_step = self.pressure_filter.step
        self._norm_step = self.normaliser.step
        self._law_step = self.law.step
        self._contact_step = self.contact.step
        self._grasp_step = self.grasp.step
        self._slip_step = self.slip.step

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._BOUND}

    def __setstate__(self, state) -> None:
        self.__dict__.update(state)
        self._bind()

    # -- state ------------------------------------------------------------------------------
    def reset(self) -> None:
        """Every block back to its initial state (the calibration is kept)."""
        self.envelope.reset()
        self.pressure_filter.reset()
        self.grasp.reset()
        if self.tactor is not None:
            self.tactor.reset()
        self.slip.reset()
        if self.pulse is not None:
            self.pulse.reset()
        self._last = [0.0, 0.0, 0.0, 0.0]   # last good emg_f, emg_x, pressure, contact_raw
        self.faults = 0

    @property
    def calibration(self) -> Calibration:
        """The calibration in use."""
        return self.normaliser.calibration

    def set_calibration(self, calibration: Calibration) -> None:
        """Use new offsets and thresholds from the next tick on (atomically)."""
        if not isinstance(calibration, Calibration):
            raise TypeError(f"expected a Calibration, got {type(calibration).__name__}")
        self.normaliser.set_calibration(calibration)

    def rezero(self, rest_envelopes) -> Calibration:
        """Re-zero: new offsets from a short rest window of envelopes ``(n, 2)``; thresholds
        kept. Returns the new calibration (also in use from the next tick)."""
        cal = _rezero(self.calibration, rest_envelopes)
        self.normaliser.set_calibration(cal)
        return cal

    # -- the tick -----------------------------------------------------------------------------
    def step(self, frame: SensorFrame) -> CommandFrame:
        ef = frame.emg_flexor
        ex = frame.emg_extensor
        p = frame.pressure
        v = frame.contact_raw
        t = frame.t
        last = self._last
        lim = INPUT_LIMIT_V
        # a chained comparison is False for NaN, so this also catches NaN and ±inf
        try:
            good = (-lim < ef < lim and -lim < ex < lim and -lim < p < lim and -lim < v < lim
                    and t - t == 0.0)
        except TypeError:                       # None or a non-number: a missing sample
            good = False
        if good:
            fault = False
            last[0] = ef
            last[1] = ex
            last[2] = p
            last[3] = v
        else:
            fault = True
            ef, ex, p, v = (float(x) if _usable(x) else last[i]
                            for i, x in enumerate((ef, ex, p, v)))
            last[0], last[1], last[2], last[3] = ef, ex, p, v

        # 1. envelope, normalisation, control law
        env_f = self._env_f
        if env_f is not None:
            ef = env_f(ef)
            ex = self._env_x(ex)
        s_f, s_x = self._norm_step(ef, ex)
        u_c, u_o = self._law_step(s_f, s_x)
        # 2. contact; 3. grasp
        side, x = self._contact_step(v)
        grasp = self._grasp_step(p)
        # 4. tactor command
        tactor = self.tactor
        if tactor is not None:
            amp, hz, env = tactor.step(side, x, grasp, self.grasp.ticks)
        else:
            amp = hz = env = 0.0
        # 5.–6. arming and detection on the low-passed pressure
        opening = u_o > 0.0 and not fault
        kind = self._slip_step(self._p_step(p), grasp, opening)
        # 7. reflexes
        pulse = self.pulse
        if pulse is not None:
            if opening:
                pulse.cancel()
            if kind:
                pulse.start(kind)
            if pulse.take():
                u_c = 1.0
                u_o = 0.0
            elif grasp and side == _PALMAR:
                u_c = self.over_grasp.step(u_c, p)
        fast = 1 if kind == FAST_SLIP else 0
        slow = 1 if kind == SLOW_SLIP else 0
        if fault:
            self.faults += 1
            return CommandFrame(t, 0.0, 0.0, 0.0, 0.0, 0.0, _NONE, 0.0, 0.0, 0.0, 0.0,
                                fast, slow, 1, ef, ex)
        # 8. motor
        return CommandFrame(t, s_f, s_x, u_c, u_o, u_c - u_o, side, x, amp, hz, env,
                            fast, slow, 0, ef, ex)

    # -- convenience ----------------------------------------------------------------------------
    def run(self, t, emg_flexor, emg_extensor, pressure, contact_raw) -> list[CommandFrame]:
        """Step through whole arrays (one sample per tick); the list of command frames."""
        step = self.step
        return [step(SensorFrame(*row)) for row in zip(
            np.asarray(t, float).tolist(), np.asarray(emg_flexor, float).tolist(),
            np.asarray(emg_extensor, float).tolist(), np.asarray(pressure, float).tolist(),
            np.asarray(contact_raw, float).tolist())]
