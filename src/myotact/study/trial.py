"""The closed loop of one trial: participant ↔ BenchDevice ↔ Controller, tick by tick.

    result = run_trial(participant, bench, controller, limit_s=60.0, rng=rng)

Per tick (1 ms): the bench device gives the :class:`~myotact.signals.SensorFrame` (its sEMG is
the participant's synthetic sEMG), ``Controller.step`` returns the command, the command goes to
the bench (motor) and the physics steps; the study's :class:`TrialScorer` follows the object and
ends the trial on success (the experimenter's button). Every policy period (default 10 ms) the
participant perceives — its own arm (``bench.proprioception()``), the tactor command through its
perception model, the incidental cues — and acts: a wrist target for the arm and the intended
muscle activity, turned into the next period's sEMG.

The participant never sees ``bench.truth()``: that is read here for scoring and recording only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from myotact.signals import TICK_S, CommandFrame, SensorFrame

__all__ = ["TrialResult", "run_trial", "task_knowledge", "RECORDED_SIGNALS"]

#: Signals of SYSTEM.md §2 that a trial records (tactor_current and env_* computed after the loop).
RECORDED_SIGNALS = (
    "emg_flexor", "emg_extensor", "env_flexor", "env_extensor", "s_flexor", "s_extensor",
    "u_close", "u_open", "motor", "pressure", "contact_raw", "contact_side", "contact_x",
    "tactor_amp", "tactor_hz", "tactor_env", "tactor_current", "aperture", "object_pos",
    "object_quat", "plate_force", "gaze_on_target",
)


@dataclass
class TrialResult:
    """One trial: outcome, the time series of every §2 signal, and bookkeeping."""

    score: float
    success: bool
    success_time_s: float
    time_remaining: float
    duration_s: float
    steps: int
    t: np.ndarray
    signals: dict
    fast_slips: int = 0
    slow_slips: int = 0
    rezeros: int = 0
    attempts: int = 0
    condition: str = ""
    participant: str = ""
    milestone_times_s: tuple = (math.nan, math.nan, math.nan)
    extra: dict = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        return self.success

    def attrs(self) -> dict:
        """Scalar attributes for the recording (``/trials/NNN``)."""
        return {"score": float(self.score), "time_remaining": float(self.time_remaining),
                "completed": bool(self.success), "duration_s": float(self.duration_s),
                "steps": int(self.steps), "rezeros": int(self.rezeros),
                "attempts": int(self.attempts), "fast_slips": int(self.fast_slips)}
