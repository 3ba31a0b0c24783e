"""What a simulated participant perceives: the tactor on the upper arm, and incidental cues.

Everything here works on what a person could sense — the tactor command of the controller (the
current that drives the C2 on the skin), the sound and stall of the hand's motor, the resistance
felt at the wrist, and the proprioception of the own arm. No physics state is read.

Tactor (silent unless the controller drives it), per the reference table (docs/participants.md):

* detection: the level ``20·log10(amp·env / 0.5 A)`` against a per-participant threshold
  (dB re 0.5 A); non-perceivers have a threshold above the maximum drive;
* side: pulsing (palmar) vs constant (dorsal), decided after an integration window; p(correct)
  rises with sensation level and with learning over trials, toward chance for short/weak cues;
* location: the perceived intensity (Weber noise, JND in dB) inverted through eq. 3,
  ``X̂ = 1 − (Î / A)²``;
* grasp: the carrier sweep 250 → 150 Hz is noticed once the relative frequency change exceeds a
  per-grasp draw of the frequency Weber fraction (may never happen);
* every percept becomes available after the participant's reaction delay.

Incidental cues (always): motor stall / sound when closing on something (p≈0.95,
150–300 ms delay), wrist resistance when pushing (thresholded force with noise, brushes often
missed), no location.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections import deque

import numpy as np
from scipy.special import ndtri

__all__ = ["PerceptionParams", "TactorPercept", "TactorPerception", "CuePerception",
           "learning_factor"]

_A_REF = 0.5   # A: the 0 dB reference drive (the paper's peak current)


@dataclass(frozen=True)
class PerceptionParams:
    """One participant's perception. The defaults are the ``[participants]`` config's central
    values (a test checks them); :class:`~myotact.participants.Population` draws every field
    from the config."""

    threshold_db: float = -30.0          # detection threshold, dB re 0.5 A
    perceives_tactor: bool = True
    jnd_intensity_db: float = 3.0        # intensity JND on the upper arm
    weber_frequency: float = 0.30        # frequency Weber fraction on the arm
    side_window_s: float = 0.35          # integration before deciding palmar/dorsal
    p_side_max: float = 0.95             # asymptotic p(correct), strong and long cue, trained
    side_full_sl_db: float = 10.0        # the side cue at full strength from this SL …
    side_full_s: float = 0.3             # … and this duration
    pulsing_depth: float = 0.5           # envelope modulation felt as pulsing (palmar)
    reaction_s: float = 0.40             # simple RT at the upper arm under a concurrent task
    off_hold_s: float = 0.2              # silence that means the vibration stopped (> pulse gap)
    sweep_need_sigma_log: float = 0.3    # per vibration, σ of log of the sweep needed
    intensity_smoothing: float = 0.1     # per period, weight of the amplitude in the intensity
    location_reread_s: float = 0.5       # a held contact's location re-read this often
    learn_r0: float = 0.55               # learning curve r(trial) = r∞ − (r∞ − r0)·e^(−trial/τ)
    learn_rinf: float = 0.90
    learn_tau_trials: float = 20.0
    # incidental cues
    p_stall_detect: float = 0.95
    stall_delay_s: float = 0.22
    stall_delay_jitter: float = 0.3      # a stall's delay × uniform(1 − j, 1 + j)
    wrist_force_threshold_n: float = 1.5  # pushing felt at the wrist above this (noisy)
    wrist_force_noise_n: float = 0.5
    wrist_force_min_n: float = 0.3       # floor of the redrawn threshold
    wrist_delay_s: float = 0.18
    push_release_frac: float = 0.5       # a push ends below this fraction of the threshold
    load_adapt_per_period: float = 0.01  # the felt normal load adapts by this per period …
    load_adapt_pushed_per_period: float = 0.002   # … and by this while a push is felt


def learning_factor(params: PerceptionParams, trial: int) -> float:
    """r(trial) of Stepp et al. 2012: how well the cue is used after ``trial`` trials (0..1)."""
    return params.learn_rinf - (params.learn_rinf - params.learn_r0) * math.exp(
        -trial / params.learn_tau_trials)


@dataclass(slots=True)
class TactorPercept:
    """The participant's current reading of the tactor (available after the reaction delay)."""

    t: float = 0.0
    felt: bool = False             # a vibration is felt now
    onset_t: float = -1.0          # when the current vibration started (percept time)
    side: int = 0                  # 0 unknown, 1 palmar, 2 dorsal (decided after the window)
    x_hat: float = float("nan")   # estimated contact location, 0 proximal .. 1 distal
    grasp: bool = False            # the frequency drop (grasp established) has been noticed
    offset_t: float = -1.0         # when the last vibration stopped (percept time)


class TactorPerception:
    """Perception of the tactor command, updated every policy period (e.g. 10 ms)."""

    def __init__(self, params: PerceptionParams, rng: np.random.Generator, trial: int = 0,
                 carrier_hz: float = 250.0):
        self.p = params
        self._rng = rng
        self.carrier_hz = carrier_hz
        self.set_trial(trial)
        self._delay = deque()
        self.percept = TactorPercept()
        self._raw_on = False
        self._raw_onset = 0.0
        self._mod_max = 0.0
        self._mod_min = 1.0
        self._amp_peak = 0.0
        self._side_decided = False
        self._sweep_need = 1.0
        self._last_x_t = 0.0
        self._last_felt_t = -1.0

    def set_trial(self, trial: int) -> None:
        self.trial = trial
        self.r = learning_factor(self.p, trial)

    def _p_side(self, sl_db: float, dur_s: float) -> float:
        # toward chance for short or weak cues; p_side_max·r from side_full_sl_db and
        # side_full_s on
        p = self.p
        strength = min(1.0, max(0.0, sl_db / p.side_full_sl_db)) * min(1.0, dur_s / p.side_full_s)
        pmax = 0.5 + (p.p_side_max - 0.5) * min(1.0, self.r / p.learn_rinf)
        return 0.5 + (pmax - 0.5) * strength

    def update(self, t: float, amp: float, hz: float, env_min: float, env_max: float
               ) -> TactorPercept:
        """Feed the command seen over the last period: amplitude (A), carrier (Hz) and the
        min/max of the envelope over the period. Returns the (delayed) percept."""
        p = self.p
        level = amp * env_max
        felt = (p.perceives_tactor and level > 0.0
                and 20.0 * math.log10(level / _A_REF) > p.threshold_db)
        ev = None
        if felt and not self._raw_on:
            self._raw_on = True
            self._raw_onset = t
            self._mod_max, self._mod_min = env_max, env_min
            self._amp_peak = amp
            self._side_decided = False
            # per-vibration draw of the frequency change needed to notice the sweep
            self._sweep_need = (p.weber_frequency
                                * math.exp(self._rng.normal(0.0, p.sweep_need_sigma_log))
                                * math.sqrt(p.learn_rinf / max(self.r, 0.1)))
            ev = ("on", t, 0.0)
        elif felt:
            self._mod_max = max(self._mod_max, env_max)
            self._mod_min = min(self._mod_min, env_min)
            a = p.intensity_smoothing
            self._amp_peak = (1.0 - a) * self._amp_peak + a * amp
        elif self._raw_on and t - self._last_felt_t >= p.off_hold_s:
            # the gaps of a pulsing vibration are not its end: it has stopped once nothing has
            # been felt for longer than a pulse gap
            self._raw_on = False
            ev = ("off", t, 0.0)
        if felt:
            self._last_felt_t = t
        if ev is not None:
            self._delay.append((t + p.reaction_s, ev))
        if self._raw_on and not self._side_decided and t - self._raw_onset >= p.side_window_s:
            self._side_decided = True
            pulsing = (self._mod_max - self._mod_min) > p.pulsing_depth
            sl = 20.0 * math.log10(max(self._amp_peak, 1e-9) / _A_REF) - p.threshold_db
            pc = self._p_side(sl, t - self._raw_onset)
            # decision variable: true modulation ±1 plus Gaussian noise giving p(correct) = pc
            sigma = 1.0 / max(ndtri(min(pc, 0.999)), 1e-3)
            d = (1.0 if pulsing else -1.0) + self._rng.normal(0.0, sigma)
            side = 1 if d > 0 else 2
            w = p.jnd_intensity_db / 20.0 * math.log(10.0)
            i_hat = self._amp_peak * math.exp(self._rng.normal(0.0, w))
            x_hat = min(1.0, max(0.0, 1.0 - (i_hat / _A_REF) ** 2))
            self._delay.append((t + p.reaction_s, ("side", side, x_hat)))
            self._last_x_t = t
        if (self._raw_on and self._side_decided and t - self._last_x_t >= p.location_reread_s):
            # a held contact: the intensity keeps telling where it is
            self._last_x_t = t
            w = p.jnd_intensity_db / 20.0 * math.log(10.0)
            i_hat = amp * math.exp(self._rng.normal(0.0, w))
            x_hat = min(1.0, max(0.0, 1.0 - (i_hat / _A_REF) ** 2))
            self._delay.append((t + p.reaction_s, ("x", 0, x_hat)))
        if self._raw_on and hz > 0 and (self.carrier_hz - hz) / self.carrier_hz > self._sweep_need:
            self._sweep_need = float("inf")
            self._delay.append((t + p.reaction_s, ("grasp", 0, 0.0)))
        # deliver due events
        pc = self.percept
        pc.t = t
        while self._delay and self._delay[0][0] <= t:
            _, (kind, a, b) = self._delay.popleft()
            if kind == "on":
                pc.felt, pc.onset_t, pc.side, pc.x_hat, pc.grasp = True, t, 0, float("nan"), False
            elif kind == "off":
                pc.felt, pc.offset_t, pc.grasp, pc.side = False, t, False, 0
            elif kind == "side" and pc.felt:
                pc.side, pc.x_hat = a, b
            elif kind == "x" and pc.felt and pc.side:
                pc.x_hat = 0.5 * (pc.x_hat + b) if math.isfinite(pc.x_hat) else b
            elif kind == "grasp" and pc.felt:
                pc.grasp = True
        return pc


class CuePerception:
    """Incidental cues of the hand: motor stall/sound and wrist resistance (always)."""

    def __init__(self, params: PerceptionParams, rng: np.random.Generator):
        self.p = params
        self._rng = rng
        self._delay = deque()
        self.stall = False          # hand perceived as stalled (closed on something or fully)
        self.push = False           # pushing against something felt at the wrist
        self.push_dir = np.zeros(3)  # felt direction of the resistance (coarse)
        self.push_t = -1.0           # percept time of the last push onset
        self.stall_t = -1.0          # percept time of the last stall onset
        self._stall_raw = False
        self._push_raw = False
        self._stall_missed = False
        self._push_thr = params.wrist_force_threshold_n
        self._f_base = None          # the load one is used to (hand weight, [x, y, z] N):
        #                              adapts in ~1 s

    def update(self, t: float, stalled: bool, wrist_force_n: np.ndarray) -> None:
        p = self.p
        if stalled and not self._stall_raw:
            self._stall_raw = True
            if self._rng.random() < p.p_stall_detect:
                j = p.stall_delay_jitter
                self._delay.append((t + p.stall_delay_s * ((1.0 - j) + 2.0 * j * self._rng.random()),
                                    ("stall", True)))
        elif not stalled and self._stall_raw:
            self._stall_raw = False
            self._delay.append((t + p.stall_delay_s, ("stall", False)))
        # the three components as Python floats: the same IEEE operations as numpy's
        # element-wise ones, without a small array per operation
        w0, w1, w2 = np.asarray(wrist_force_n, float).tolist()
        fb = self._f_base
        if fb is None:
            fb = self._f_base = [w0, w1, w2]
        d0, d1, d2 = w0 - fb[0], w1 - fb[1], w2 - fb[2]
        # a person feels a change of load, not the steady weight of the hand
        g = p.load_adapt_per_period if not self._push_raw else p.load_adapt_pushed_per_period
        fb[0] += g * d0
        fb[1] += g * d1
        fb[2] += g * d2
        f = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if not self._push_raw and f > self._push_thr:
            self._push_raw = True
            direction = np.array([d0, d1, d2]) / max(f, 1e-9)
            self._delay.append((t + p.wrist_delay_s, ("push", direction)))
        elif self._push_raw and f < p.push_release_frac * self._push_thr:
            self._push_raw = False
            self._push_thr = max(p.wrist_force_min_n, p.wrist_force_threshold_n
                                 + self._rng.normal(0.0, p.wrist_force_noise_n))
            self._delay.append((t + p.wrist_delay_s, ("push", None)))
        while self._delay and self._delay[0][0] <= t:
            _, (kind, val) = self._delay.popleft()
            if kind == "stall":
                if val and not self.stall:
                    self.stall_t = t
                self.stall = val
            elif val is None:
                self.push = False
            else:
                self.push = True
                self.push_t = t
                self.push_dir = val
