"""The population model and the simulated participant.

:func:`draw_cohort` draws ``n`` participants from the documented distributions of the
``[participants]`` config section. Participant ``i`` of a cohort is drawn from its own generator
(the cohort's seed and ``i``), so a seed gives the same people whatever the conditions of the
study; which condition each takes is the protocol's business (``myotact.study``): a participant
never knows it. A :class:`Participant` owns its sEMG synthesiser (whose drift persists across
trials), its perception parameters and its behaviour parameters; per trial it builds a fresh
:class:`~myotact.participants.policy.Policy`, and between trials it learns where to aim (a
Kalman update, :meth:`Participant.end_trial`) and what the tactor's cue means.

The participant runs the calibration procedure on its own sEMG
(:meth:`Participant.calibration_windows` → ``myotact.control.calibrate`` in the study layer)
and learns from the resulting thresholds how hard to contract for a wanted speed
(:meth:`Participant.learn_calibration`) — as a person does in practice.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from myotact.config import Config, ParticipantsConfig
from myotact.participants.emg import EmgParams, EmgSynth
from myotact.participants.perception import (CuePerception, PerceptionParams, TactorPerception)
from myotact.participants.policy import (Action, Policy, PolicyParams, Proprioception,
                                         TaskKnowledge, TrialRngs)

__all__ = ["ParticipantParams", "Participant", "Population", "draw_cohort"]

#: :class:`PerceptionParams` fields that are ``[participants]`` keys of the same name (the same
#: for everyone; the drawn ones are set in :meth:`Population.draw`)
_PERCEPTION_KEYS = ("side_window_s", "p_side_max", "side_full_sl_db", "side_full_s",
                    "pulsing_depth", "off_hold_s", "sweep_need_sigma_log", "intensity_smoothing",
                    "location_reread_s", "stall_delay_jitter", "wrist_force_min_n",
                    "wrist_delay_s", "push_release_frac", "load_adapt_per_period",
                    "load_adapt_pushed_per_period")


@dataclass(frozen=True)
class ParticipantParams:
    """Everything that makes one simulated person (drawn by :class:`Population`)."""

    participant_id: str
    seed: int
    emg: EmgParams
    perception: PerceptionParams
    policy: PolicyParams
    coactivation: float
    skill: float


class Population:
    """The documented distributions of participant parameters (a ``[participants]`` section)."""

    def __init__(self, config: Config | ParticipantsConfig | None = None):
        if config is None:
            config = Config.default()
        self.cfg = getattr(config, "participants", config)

    def draw(self, participant_id: str, rng: np.random.Generator) -> ParticipantParams:
        c = self.cfg
        lg = lambda med, s: float(med * math.exp(rng.normal(0.0, s)))   # noqa: E731
        u = lambda lo, hi: float(rng.uniform(min(lo, hi), max(lo, hi)))  # noqa: E731
        drift = math.exp(c.drift_sigma_log * float(np.clip(rng.standard_normal(),
                                                            -c.drift_max_sd, c.drift_max_sd)))
        # a person-level amplitude (skin, subcutaneous fat) and a smaller per-site ratio
        person = lg(c.mvc_median_v, c.mvc_sigma_log * math.sqrt(c.mvc_person_var_frac))
        site = c.mvc_sigma_log * math.sqrt(c.mvc_site_var_frac)
        emg = EmgParams(
            mvc_rms_flexor_v=lg(person, site),
            mvc_rms_extensor_v=lg(person, site),
            crosstalk_fx=u(c.crosstalk_lo, c.crosstalk_hi),
            crosstalk_xf=u(c.crosstalk_lo, c.crosstalk_hi),
            baseline_rms_v=c.baseline_rms_v, tau_on_s=c.tau_on_s, tau_off_s=c.tau_off_s,
            gain_walk_per_sqrt_h=c.gain_walk_per_sqrt_h * drift,
            offset_walk_per_sqrt_10min=c.offset_walk_per_sqrt_10min * drift,
            offset_bias_per_10min=c.offset_bias_per_10min * drift)
        perceives = bool(rng.random() >= c.p_non_perceiver)
        perc = PerceptionParams(
            threshold_db=float(rng.normal(c.threshold_db_mean, c.threshold_db_sd))
            if perceives else c.non_perceiver_threshold_db,
            perceives_tactor=perceives,
            jnd_intensity_db=u(c.jnd_db_lo, c.jnd_db_hi),
            weber_frequency=u(c.weber_freq_lo, c.weber_freq_hi),
            reaction_s=max(c.reaction_s_min, float(rng.normal(c.reaction_s_mean, c.reaction_s_sd))),
            learn_r0=u(c.learn_r0_lo, c.learn_r0_hi), learn_rinf=c.learn_rinf,
            learn_tau_trials=u(c.learn_tau_lo, c.learn_tau_hi),
            p_stall_detect=c.p_stall_detect,
            stall_delay_s=c.stall_delay_s,
            wrist_force_threshold_n=max(c.wrist_force_min_n,
                                        float(rng.normal(c.wrist_force_n, c.wrist_force_sd_n))),
            wrist_force_noise_n=c.wrist_force_sd_n,
            **{k: getattr(c, k) for k in _PERCEPTION_KEYS})
        skill = math.exp(rng.normal(0.0, c.skill_sigma_log))
        look_q = float(rng.beta(c.look_away_a, c.look_away_b))
        pol = PolicyParams.from_config(
            c,
            start_delay_s=u(c.start_delay_lo_s, c.start_delay_hi_s),
            reach_speed_m_s=c.reach_speed_m_s * skill,
            approach_speed_m_s=c.approach_speed_m_s * skill,
            explore_speed_m_s=c.explore_speed_m_s * skill,
            transport_speed_m_s=c.transport_speed_m_s * skill,
            bias_along_m=float(rng.normal(c.reach_bias_mean_m, c.reach_bias_sd_m)),
            bias_lateral_m=float(rng.normal(0.0, c.reach_bias_sd_m * c.reach_bias_lateral_frac)),
            close_s=float(np.clip(rng.normal(c.close_s_mean, c.close_s_sd), c.close_s_min,
                                  c.close_s_max)),
            close_hold_s=float(c.close_hold_s * math.exp(rng.normal(0.0, c.close_hold_sd_log))),
            search_step_m=c.search_step_m * math.sqrt(skill),
            explore_taps=int(rng.integers(min(c.explore_taps_lo, c.explore_taps_hi),
                                          max(c.explore_taps_lo, c.explore_taps_hi) + 1)),
            criterion=u(c.criterion_lo, c.criterion_hi),
            look_away_rate_hz=look_q / ((1.0 - look_q) * c.glance_mean_s))
        seed = int(rng.integers(0, 2**63 - 1))
        return ParticipantParams(participant_id, seed, emg, perc, pol,
                                 coactivation=c.coactivation, skill=skill)


def draw_cohort(n: int, seed: int, config: Config | None = None) -> list["Participant"]:
    """``n`` participants (ids ``P01``…) for a study of ``seed``; participant i from its own
    generator ``default_rng([seed, i])``, so the cohort does not depend on the conditions.

    With ``exclude_non_perceivers`` every recruit is screened with the tactor and one who cannot
    feel it is replaced by a new draw of the same generator (the paper recruited 17 and excluded
    its one non-perceiver) — whatever group they would join.
    """
    if n < 1:
        raise ValueError(f"n = {n}: expected at least one participant")
    config = config if config is not None else Config.default()
    pop = Population(config)
    out = []
    for i in range(n):
        pid = f"P{i + 1:02d}"
        rng = np.random.default_rng([int(seed) % 2**63, i])
        while True:
            par = pop.draw(pid, rng)
            if not (config.participants.exclude_non_perceivers
                    and not par.perception.perceives_tactor):
                break
        out.append(Participant(par))
    return out


class Participant:
    """One simulated person: sEMG, perception and behaviour.

    Per trial: :meth:`begin_trial` (with what the person knows of the task), then every policy
    period :meth:`act` (percepts in, :class:`Action` out) and :meth:`emg_block` (the sEMG of that
    period from the action's intents).
    """

    def __init__(self, params: ParticipantParams):
        self.params = params
        self.id = params.participant_id
        seed = int(params.seed) % 2**63
        #: the electrodes' re-placement (the experimenter's draws)
        self._rng = np.random.default_rng([seed, 1])
        self.emg = EmgSynth(params.emg, np.random.default_rng([seed, 0]))
        self.trials_done = 0
        self._map = None            # learned (offset, lower, upper, mvc_env) per channel
        self.policy: Policy | None = None
        self.tactor: TactorPerception | None = None
        #: the aim correction learned over trials (m, world; horizontal) and its variance
        #: (m², the state-space model's P): see end_trial
        self.aim_correction = np.zeros(3)
        self.aim_var_m2 = params.policy.aim_prior_sd_m ** 2
        #: closures taken as held so far: [a vibration was felt, none was]
        self.cue_experience = [0, 0]

    @property
    def cue_trust(self) -> float:
        """How much the tactor's cue is trusted (0..1): learned from the closures taken as
        held, felt ÷ (felt + silent + n0). Never felt: 0."""
        felt, silent = self.cue_experience
        return felt / (felt + silent + self.params.policy.cue_trust_n0)

    # -- calibration -----------------------------------------------------------------------
    def calibration_windows(self, window_s: float = 5.0, block: int = 10):
        """(rest, flexion, extension) raw sEMG, (n, 2) each: the three 5 s recordings of the
        calibration (rest with the arm lifted and still; flexion MVC; extension MVC)."""
        co = self.params.coactivation
        rest = self.emg.hold(0.0, 0.0, window_s, block)
        self.emg.hold(0.0, 0.0, 1.0, block)
        flex = self.emg.hold(1.0, co, window_s, block)
        self.emg.hold(0.0, 0.0, 2.0, block)
        ext = self.emg.hold(co, 1.0, window_s, block)
        self.emg.hold(0.0, 0.0, 1.0, block)
        return rest, flex, ext

    def reposition_electrodes(self) -> None:
        """The experimenter re-places the electrodes after a failed calibration: less crosstalk
        (a new draw in the lower half of the range), same person."""
        e = self.params.emg
        lo = 0.5 * min(e.crosstalk_fx, e.crosstalk_xf)
        new = dataclasses.replace(e, crosstalk_fx=float(self._rng.uniform(lo, e.crosstalk_fx)),
                                  crosstalk_xf=float(self._rng.uniform(lo, e.crosstalk_xf)))
        self.params = dataclasses.replace(self.params, emg=new)
        self.emg = EmgSynth(new, np.random.default_rng(self._rng.integers(2**63 - 1)))

    def rest_window(self, duration_s: float = 1.0, block: int = 10) -> np.ndarray:
        """Raw sEMG of a rest window (a re-zero)."""
        return self.emg.hold(0.0, 0.0, duration_s, block)

    def learn_calibration(self, calibration, mvc_env=None) -> None:
        """Learn (in practice) how hard to contract for a wanted normalised command.

        ``calibration`` has the attributes of ``[calibration]`` (offset_*, lower_*, upper_*) or
        is its dict; ``mvc_env`` = the mean offset-corrected envelopes at MVC (flexor, extensor);
        by default twice the upper thresholds (upper = 50 % of the MVC mean, paper §II-B-1).
        """
        get = (calibration.get if isinstance(calibration, dict)
               else lambda k: getattr(calibration, k))
        lo = np.array([get("lower_flexor"), get("lower_extensor")], float)
        up = np.array([get("upper_flexor"), get("upper_extensor")], float)
        mvc = 2.0 * up if mvc_env is None else np.asarray(mvc_env, float)
        if not np.all(mvc > 0):
            raise ValueError(f"MVC envelopes {mvc}: expected positive values")
        self._map = (lo, up, mvc)

    def intent_for_s(self, s_f: float, s_x: float) -> tuple[float, float]:
        """Activation (fraction of MVC) the person produces to aim at commands S_f, S_x.

        Envelope ∝ sqrt(activation), so a wanted envelope e needs activation (e / e_MVC)².
        """
        if s_f <= 0 and s_x <= 0:
            return 0.0, 0.0
        if self._map is None:
            raise RuntimeError(f"participant {self.id}: learn_calibration() before acting")
        lo, up, mvc = self._map
        s_max = self.params.policy.command_s_max
        out = []
        for s, i in ((s_f, 0), (s_x, 1)):
            if s <= 0:
                out.append(0.0)
                continue
            env = lo[i] + min(s, s_max) * (up[i] - lo[i])
            out.append(min(1.0, (env / mvc[i]) ** 2))
        return out[0], out[1]

    # -- trials ----------------------------------------------------------------------------
    def begin_trial(self, knowledge: TaskKnowledge, rng: np.random.Generator,
                    trial_index: int | None = None, carrier_hz: float = 250.0,
                    vision: bool = False) -> None:
        """``rng``: the trial's generator; the trial's sources of randomness (memory, motor,
        senses, gaze, the tactor's and the incidental cues' perception) are each spawned from
        it."""
        idx = self.trials_done if trial_index is None else trial_index
        p = self.params
        rngs = TrialRngs.spawn(rng)
        tactor_rng, cue_rng = rng.spawn(2)
        self.tactor = TactorPerception(p.perception, tactor_rng, trial=idx, carrier_hz=carrier_hz)
        cues = CuePerception(p.perception, cue_rng)
        self.policy = Policy(p.policy, knowledge, rngs, self.intent_for_s, cues,
                             reaction_s=p.perception.reaction_s, vision=vision,
                             aim_correction=self.aim_correction, cue_trust=self.cue_trust)
        self._vision = bool(vision)
        self._action = None

    def end_trial(self, success: bool | None = None) -> None:
        """The trial is over (``success``: the experimenter ended it; not used — the person
        learns from what they perceived).

        The aim: a state-space model of where the object is relative to the practised pose.
        Between trials its variance grows by ``aim_process_sd_m²``; the trial's lesson (the
        last grasp carried to the set-down, against where the object was first believed to be:
        :class:`~myotact.participants.policy.Lesson`) corrects it with the Kalman gain
        ``K = P / (P + R)``, R the lesson's variance plus the reach's variable error — a felt
        contact location is a precise lesson, a grasp told only by the stall a poorer one.
        The same rule in every condition; practice with vision teaches no correction (the hand
        was watched, its reach errors are not the blind ones). The cue: every closure taken as
        held counts as felt or silent (``cue_trust``).
        """
        self.trials_done += 1
        pol = self.policy
        if pol is None:
            return
        self.cue_experience[0] += pol.cue_experience[0]
        self.cue_experience[1] += pol.cue_experience[1]
        pp = self.params.policy
        self.aim_var_m2 += pp.aim_process_sd_m ** 2
        les = pol.lesson
        if self._vision or les is None:
            return
        d = np.asarray(les.offset_m, float)
        if float(np.linalg.norm(d)) > pp.lesson_max_m:   # not the same object position
            return
        reach = np.asarray(pol.k.grasp_pos, float) - np.asarray(pol.k.home_pos, float)
        reach_sd = pp.sd_along_frac * float(np.linalg.norm(reach[:2]))
        r = les.sd_m ** 2 + reach_sd ** 2
        gain = self.aim_var_m2 / (self.aim_var_m2 + r)
        self.aim_correction = self.aim_correction + gain * d
        self.aim_var_m2 *= 1.0 - gain

    def act(self, proprio: Proprioception, tactor_amp: float, tactor_hz: float,
            env_min: float, env_max: float, trial_over: bool = False) -> Action:
        """One policy period: perceive, decide."""
        tp = self.tactor.update(proprio.t, tactor_amp, tactor_hz, env_min, env_max)
        self._action = self.policy.step(proprio, tp, trial_over)
        return self._action

    def emg_block(self, n: int) -> np.ndarray:
        """Raw sEMG (n, 2) for the current action's intents."""
        a = self._action
        if a is None:
            return self.emg.synthesise(0.0, 0.0, n)
        return self.emg.synthesise(a.flexor, a.extensor, n)
