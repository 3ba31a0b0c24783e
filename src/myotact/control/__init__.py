"""myotact.control — the per-tick sensorimotor controller (pure; no I/O).

    from myotact.control import Controller, calibrate, detect_slips, TactorSynth

Blocks (each causal, with its own state): :class:`EnvelopeFilter` (§3.1), :func:`calibrate` /
:class:`Calibration` (§3.2), :class:`Normaliser` and :class:`ProportionalLaw` (eqs. 1–2),
:class:`ContactDecoder` and :class:`PressureFilter` (§3.4), :class:`TactorCommand` (eq. 3) and
:class:`TactorSynth`, :class:`OverGrasp`, :class:`SlipDetector` / :func:`detect_slips` sharing
:class:`SlipCore` (eqs. 4–6), composed by condition in :class:`Controller`.
"""
from myotact.control.calibration import Calibration, CalibrationError, calibrate, rezero
from myotact.control.contact import ContactDecoder
from myotact.control.controller import Controller, resolve_condition
from myotact.control.envelope import EnvelopeFilter
from myotact.control.feedback import TactorCommand
from myotact.control.law import MotorAdapter, Normaliser, ProportionalLaw
from myotact.control.pressure import GraspDetector, PressureFilter, hold_last_good
from myotact.control.reflex import (OverGrasp, ReflexPulse, SlipCore, SlipDetector, SlipEvents,
                                    detect_slips)
from myotact.control.synth import TactorSynth

__all__ = [
    "Controller", "resolve_condition", "calibrate", "rezero", "Calibration", "CalibrationError",
    "detect_slips", "SlipEvents", "TactorSynth", "EnvelopeFilter", "TactorCommand", "Normaliser",
    "ProportionalLaw", "ContactDecoder", "PressureFilter", "GraspDetector", "hold_last_good",
    "OverGrasp", "ReflexPulse", "SlipCore", "SlipDetector", "MotorAdapter",
]
