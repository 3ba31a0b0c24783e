"""The no-vision reach-to-pick-and-place behaviour: a sensorimotor observer.

The policy runs at a human rate (every ``period_s``, default 10 ms). Its inputs are only what the
person senses — :class:`Proprioception` of the own arm and hand (wrist position with the published
proprioceptive error, the load felt at the wrist, the motor's sound and stall, the clatter of the
object falling) and the :class:`~myotact.participants.perception.TactorPercept` of the tactor
through the perception model — and what the participant *knows* before the trial (the layout
learned in practice with vision, remembered with error: :class:`TaskKnowledge`). It never reads
the condition: a tactor that never vibrates is a silent percept, nothing more.

Each period has three stages (:meth:`Policy.step`):

1. **notice** — the percepts of this period (:class:`Notice`) and three small monitors of a hand
   that does not obey: :class:`TwitchMonitor` (the open hand heard closing by itself),
   :class:`DriftMonitor` (fingers moving without intent) and :class:`EffortMonitor` (a command
   the hand does not answer: squeeze harder, then re-zero);
2. **believe and decide** — one handler per phase (the table :attr:`Policy._HANDLERS`) updates
   the beliefs — :class:`HandBelief` (is the object in the hand: a log-odds sum of the heard
   finger travel and the tactor's cue weighted by the trust learned in it) and
   :class:`ObjectBelief` (where the object is: hypotheses weighed by failed searches) — and
   decides from them with the person's one decision criterion;
3. **act** — the intended command with signal-dependent noise, turned into activation through
   the participant's calibration map, and the wrist target (min-jerk segments whose endpoints
   carry signal-dependent noise).

Phases: START → REACH → APPROACH → (PROBE: taps that locate the object; SWEEP) → CLOSE →
(ADJUST) → LIFT → TRANSPORT → LOWER → OPEN → RETRACT → WAIT (→ REACH) ; BACKOFF after a failed attempt;
REZERO can interrupt when drift makes the hand misbehave; DONE when the trial is over.
Every constant is a ``[participants]`` config key (docs/participants.md lists their sources).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from myotact.participants.monitors import DriftMonitor, EffortMonitor, TwitchMonitor
from myotact.participants.observer import HandBelief, Lesson, ObjectBelief
from myotact.participants.perception import CuePerception, TactorPercept
from myotact.signals import min_jerk

#: m/s², the bench's gravity (MuJoCo's default): an object's weight is its mass × this
GRAVITY_M_S2 = 9.81

__all__ = ["TaskKnowledge", "Proprioception", "Action", "PolicyParams", "Policy", "Phase",
           "TrialRngs", "HandBelief", "ObjectBelief", "Notice", "TwitchMonitor", "DriftMonitor",
           "EffortMonitor", "Lesson"]


@dataclass(frozen=True)
class TaskKnowledge:
    """What the participant learned in practice (with vision), before the trial starts.

    All in the bench's world frame (m). ``approach_dir``: horizontal unit vector along which the
    wrist moves into the grasp; ``finger_dir``: horizontal unit vector from the thumb toward the
    fingers (the side a dorsal contact comes from); ``grasp_pos``: wrist position with the object
    well between thumb and fingers; ``place_pos``: wrist position with the held object in the end
    bin; ``bin_half_width_m``: the end bin's inner half-width (seen in practice);
    ``open_aperture_m`` / ``object_diameter_m``: how far the hand closes before it stops on
    the object; ``closing_speed_m_s``: finger speed at full command. Where on the fingers a
    good grasp touches is learned too: the ``x_good`` key of :class:`PolicyParams`.
    """

    home_pos: np.ndarray
    home_quat: np.ndarray
    grasp_pos: np.ndarray
    grasp_quat: np.ndarray
    place_pos: np.ndarray
    rezero_pos: np.ndarray
    approach_dir: np.ndarray
    finger_dir: np.ndarray
    finger_length_m: float = 0.08
    open_aperture_m: float = 0.10
    object_diameter_m: float = 0.02
    closing_speed_m_s: float = 0.3
    bin_half_width_m: float = 0.016
    object_weight_n: float = math.nan     # felt when lifting it in practice (from_geometry)

    @classmethod
    def from_geometry(cls, geo) -> "TaskKnowledge":
        """From the bench's nominal layout (``Bench.geometry``: what the experimenter set up and
        a person remembers after practice with vision; never the live object state)."""
        f = lambda name: np.array(getattr(geo, name), dtype=float)   # noqa: E731
        return cls(home_pos=f("home_pos"), home_quat=f("hand_quat"), grasp_pos=f("grasp_pos"),
                   grasp_quat=f("hand_quat"), place_pos=f("place_pos"),
                   rezero_pos=f("rezero_pos"), approach_dir=f("approach_dir"),
                   finger_dir=f("finger_dir"), finger_length_m=float(geo.finger_length_m),
                   open_aperture_m=float(geo.open_aperture_m),
                   object_diameter_m=float(geo.object_diameter_m),
                   closing_speed_m_s=float(geo.closing_speed_m_s),
                   bin_half_width_m=0.5 * float(geo.end_bin_size[0]) - float(geo.bin_wall_m),
                   object_weight_n=GRAVITY_M_S2 * float(geo.object_mass_kg))


@dataclass(slots=True)
class Proprioception:
    """What a person senses of their own arm and hand in one period (before the
    proprioceptive error the policy adds)."""

    t: float
    wrist_pos: np.ndarray
    wrist_force_n: np.ndarray      # resistance felt at the wrist (weld force), N
    finger_speed_m_s: float        # motor sound: the fingers' speed (signed, + closing)
    stalled: bool                  # motor driven but fingers not moving
    heard_fall: bool = False       # the bench's clatter cue: the object hit the floor


@dataclass(slots=True)
class Action:
    wrist_pos: np.ndarray
    wrist_quat: np.ndarray
    flexor: float = 0.0
    extensor: float = 0.0
    gaze_on_target: bool = True
    rezero: bool = False           # request a re-zero now (the hand is at the re-zero position)


class Phase(IntEnum):
    START = 0
    REACH = 1
    APPROACH = 2
    CLOSE = 3
    BACKOFF = 4
    LIFT = 5
    TRANSPORT = 6
    LOWER = 7
    OPEN = 8
    RETRACT = 9
    WAIT = 10
    REZERO = 11
    DONE = 12
    PROBE = 13
    ADJUST = 14
    SWEEP = 15


@dataclass(frozen=True)
class PolicyParams:
    """One participant's behaviour: every field from the ``[participants]`` config section
    (drawn per person by :class:`~myotact.participants.Population`); :meth:`from_config` gives
    the central values of the distributions (no draw)."""

    period_s: float
    start_delay_s: float
    reach_speed_m_s: float
    approach_speed_m_s: float
    explore_speed_m_s: float
    transport_speed_m_s: float
    back_off_m: float
    overshoot_m: float
    # reach error (memory-guided, no vision) and proprioception
    bias_along_m: float
    bias_lateral_m: float
    sd_along_frac: float
    sd_lateral_deg: float
    sd_height_m: float
    sd_yaw_deg: float
    place_sd_m: float
    release_sd_m: float
    proprio_sd_m: float
    proprio_sd_z_frac: float
    motor_endpoint_cv: float
    lift_m: float
    # motor intent (as normalised command S the person aims for)
    close_s: float
    open_s: float
    close_hold_s: float
    close_give_up_s: float
    open_time_s: float
    command_cv: float
    # belief and decisions
    criterion: float
    hold_prior: float
    travel_noise: float
    heard_speed_cv: float
    heard_gain_min: float
    travel_hold_m: float
    travel_empty_m: float
    p_vibration_held: float
    p_vibration_empty: float
    p_dorsal_held: float
    p_dorsal_empty: float
    cue_trust_n0: float
    miss_likelihood: float
    # exploration and search
    explore_taps: int
    tap_push_m: float
    search_step_m: float
    search_max: int
    x_tolerance: float
    x_deeper: float
    max_adjust: int
    wait_s: float
    # learning of the aim
    aim_prior_sd_m: float
    aim_process_sd_m: float
    lesson_window_sd_m: float
    lesson_max_m: float
    # gaze
    look_away_rate_hz: float
    glance_mean_s: float
    look_away_boost: float
    look_away_boost_s: float
    # a hand that does not obey
    rezero_travel_s: float
    rezero_rest_s: float
    max_rezeros: int
    misbehave_s: float
    unintended_travel_m: float
    quiet_s: float
    reopen_s: float
    reopen_max_s: float
    twitch_again_s: float
    effort_wait_s: float
    effort_rise_s: float
    stuck_force_n: float
    stuck_raise_m: float
    retract_m: float
    dorsal_shift_m: float
    touch_wait_s: float
    side_wait_s: float
    load_sd_frac: float
    short_travel_frac: float
    rim_high_m: float
    # constants of the movements, the senses and the decisions (each a config key)
    vision_error_frac: float
    release_sd_z_frac: float
    place_sd_z_frac: float
    search_rings: int
    search_side_depth_frac: float
    min_move_s: float
    pregrasp_raise_m: float
    motor_quiet_m_s: float
    still_m_s: float
    moved_m: float
    intent_settle_s: float
    close_settle_s: float
    cue_expect_trust: float
    location_hedge: float
    adjust_min_m: float
    adjust_open_frac: float
    adjust_delay_s: float
    location_sd_min_m: float
    carry_settle_s: float
    load_slow_s: float
    load_fast_s: float
    lost_x_min: float
    drop_raise_m: float
    place_margin_m: float
    release_raise_m: float
    rezero_settle_s: float
    rezero_open_delay_s: float
    x_good: float
    command_s_max: float
    over_walls_far_m: float
    over_walls_clear_m: float
    glance_shape: float
    # the monitors' (myotact.participants.monitors)
    twitch_speed_m_s: float
    drift_speed_m_s: float
    misbehave_decay: float
    unintended_decay_m_s: float
    effort_closed_m: float
    opening_heard_m: float
    opening_grace_s: float
    tap_distance_cv: float
    tap_hold_m: float
    tap_centre_min_m: float
    sweep_m: float
    thumb_width_m: float
    finger_width_m: float

    @classmethod
    def from_config(cls, config=None, **draws) -> "PolicyParams":
        """The parameters of a ``[participants]`` section (a ``Config`` or the section) at the
        central values of its distributions; ``draws`` replace fields (the population's
        per-person draws)."""
        if config is None:
            from myotact.config import Config
            config = Config.default()
        c = getattr(config, "participants", config)
        look_q = c.look_away_a / (c.look_away_a + c.look_away_b)
        central = dict(
            period_s=c.policy_period_s,
            start_delay_s=0.5 * (c.start_delay_lo_s + c.start_delay_hi_s),
            reach_speed_m_s=c.reach_speed_m_s, approach_speed_m_s=c.approach_speed_m_s,
            transport_speed_m_s=c.transport_speed_m_s, bias_along_m=c.reach_bias_mean_m,
            bias_lateral_m=0.0, sd_along_frac=c.reach_sd_along_frac,
            sd_lateral_deg=c.reach_sd_lateral_deg, sd_height_m=c.reach_sd_height_m,
            sd_yaw_deg=c.reach_sd_yaw_deg, close_s=c.close_s_mean,
            criterion=0.5 * (c.criterion_lo + c.criterion_hi),
            explore_taps=int(round(0.5 * (c.explore_taps_lo + c.explore_taps_hi))),
            look_away_rate_hz=look_q / ((1.0 - look_q) * c.glance_mean_s))
        names = {f.name for f in fields(cls)}
        same = {n: getattr(c, n) for n in names if n not in central and hasattr(c, n)}
        out = {**same, **central, **draws}
        missing = names - set(out)
        if missing:
            raise TypeError(f"PolicyParams: no config key for {sorted(missing)}")
        return cls(**out)


@dataclass(frozen=True)
class TrialRngs:
    """The trial's independent sources of randomness, each its own generator (a silent cue
    does not shift the other draws)."""

    memory: np.random.Generator      # reach, orientation, end-bin and release memory errors
    motor: np.random.Generator       # command and endpoint noise
    senses: np.random.Generator      # proprioception, felt distances
    gaze: np.random.Generator        # glances away
    hearing: np.random.Generator     # the motor's sound: the finger speed as heard

    @classmethod
    def spawn(cls, rng: np.random.Generator) -> "TrialRngs":
        return cls(*rng.spawn(5))


class Notice(NamedTuple):
    """What was noticed in one period (a named tuple: one is made every period)."""

    t: float
    dt: float
    done: bool                  # the current movement segment has ended
    felt: bool                  # a vibration is felt now
    side: int                   # its side (0 unknown, 1 palmar, 2 dorsal)
    tp: TactorPercept | None
    clatter: bool               # the object's clatter on the floor began


def _wrist_fz(pr: Proprioception) -> float:
    """The vertical pull felt at the wrist (N, − down: the hand's load on the arm)."""
    return float(pr.wrist_force_n[2]) if len(pr.wrist_force_n) > 2 else 0.0


def _quat_yaw(q: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Rotate quaternion q (w, x, y, z) by yaw about world z."""
    c, s = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    w, x, y, z = q
    return np.array([c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w])


#: where a participant moves an object that stood on the end bin's rim, in steps of the bin's
#: clearance (along the carry, across it) from where it first stood: along the carry first,
#: forward and back (a memory-guided movement errs mostly along its direction, Gordon et al.
#: 1994), then across it, the diagonals, and a second ring along and across
_RIM_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1), (2, 0),
              (-2, 0), (0, 2), (0, -2))
#: numerical guard: a horizontal distance below this (m) has no direction
_TINY_M = 1e-6
#: a min-jerk segment's peak speed is 1.875 × its mean speed (mathematics of the profile)
_MIN_JERK_PEAK = 1.875
#: numerical guard: movement speeds are at least this (m/s)
_SLOW_M_S = 1e-3
#: an opening that is to go on is extended by this many policy periods (so it carries to the
#: next period; not a model constant)
_KEEP_PERIODS = 2.0
_HEAR_BLOCK = 256      # normal draws of the hearing generator taken at a time
_PATH_S = 1.0          # s: a tap's recent wrist targets kept (longer than any percept delay)

#: phases in which the hand is meant to be open and still (a closing heard then is a twitch)
_OPEN_PHASES = frozenset((Phase.START, Phase.REACH, Phase.APPROACH, Phase.PROBE, Phase.SWEEP,
                          Phase.WAIT))
#: phases in which nothing is intended of the hand (drift shows as fingers moving)
_IDLE_PHASES = frozenset((Phase.START, Phase.REACH, Phase.APPROACH, Phase.BACKOFF, Phase.LIFT,
                          Phase.TRANSPORT, Phase.LOWER, Phase.WAIT, Phase.PROBE,
                          Phase.SWEEP))
_AT_REST_OPEN = frozenset((Phase.START, Phase.REACH, Phase.APPROACH, Phase.WAIT))
#: phases in which an opening of the hand is kept up (after a failed or adjusted grasp, at the end)
_OPENING_PHASES = frozenset((Phase.BACKOFF, Phase.ADJUST, Phase.DONE))


class Policy:
    """One participant's behaviour in one trial (create per trial).

    ``rngs``: the trial's :class:`TrialRngs`; ``cues``: the incidental cues' perception;
    ``aim_correction``: what was learned in earlier trials about where to aim; ``cue_trust``:
    how much the person has learned to trust the tactor (0..1, see :class:`HandBelief`).
    After the trial, :attr:`lesson` is what it taught about the aim (or None) and
    :attr:`cue_experience` the closures taken as held with and without a vibration felt.
    """

    def __init__(self, params: PolicyParams, know: TaskKnowledge, rngs: TrialRngs,
                 intent_for_s, cues: CuePerception, reaction_s: float = 0.4,
                 vision: bool = False, aim_correction=None, cue_trust: float = 0.0):
        self.p = params
        self.k = know
        self.rngs = rngs
        self.intent_for_s = intent_for_s   # (S_flexor, S_extensor) → (a_f, a_x)
        self.cues = cues
        self._reaction = reaction_s
        #: practice with vision: the hand and object are watched, so reach and placement
        #: errors are those of visually guided movement (× 0.2) and the gaze is on the hand
        self.vision = bool(vision)
        self._err = params.vision_error_frac if self.vision else 1.0
        self._aim = np.zeros(3) if aim_correction is None else np.asarray(aim_correction, float)
        self.cue_trust = float(cue_trust)
        self.cue_experience = [0, 0]      # closures taken as held: [vibration felt, silent]
        self.lesson: Lesson | None = None
        self.first_belief = None
        self._grasp_candidate = None      # (position, sd) of the current grasp's lesson
        s = rngs.senses
        e = params.proprio_sd_m
        self._proprio_err = s.normal(0.0, 1.0, 3) * np.array([e, e, e * params.proprio_sd_z_frac])
        a = np.asarray(know.approach_dir, float)
        self._a = a
        self._n = np.array([-a[1], a[0], 0.0])
        self.phase = Phase.START
        self.t_phase = 0.0
        self.n_attempts = 0
        self.n_search = 0
        self.n_adjust = 0
        self.rezeros = 0
        self.glance_until = -1.0
        self.boost_until = -1.0
        self._seg = None
        #: the wrist target, in the felt frame (the output subtracts the proprioceptive error)
        self._target = np.array(know.home_pos, float) + self._proprio_err
        self._quat = np.array(know.home_quat, float)
        self._grasp_quat = np.array(know.grasp_quat, float)
        self._travel = 0.0
        self._path_len = max(1, int(round(_PATH_S / params.period_s)))
        self._hear_z = rngs.hearing.standard_normal(_HEAR_BLOCK).tolist()
        self._hear_i = 0
        self._heard_gain = self._new_heard_gain()
        self._heard_v = 0.0
        self._quiet = 0.0
        self._stall_t = -1.0
        self._opening_until = -1.0
        self._held = False
        self.hand = HandBelief(params, self.cue_trust)
        self.trusts_cue = self.cue_trust > 0.0
        self.where = ObjectBelief(params.miss_likelihood)
        self._site = "start"
        self._load_ref = None
        self._after_rezero = Phase.START
        self._last_t = 0.0
        self._last_intent_t = -1.0
        self._last_close_t = -1.0
        self._rezero_leg = 0
        self._rest_from = 0.0
        self._taps = 0
        self._tap_out = False
        self._tap_home = self._target.copy()
        self._probe_path = deque(maxlen=self._path_len)
        self._centring = False
        self._sweep_between = True
        self._sweep_after_return = False
        self._alt_shift = None          # the touches' other reading (m, against the taps)
        self._t_touch = 0.0
        self._reach_end = -1.0
        self._approach_touched = 0
        self._touches: list = []
        self._legs: list = []
        self._stall_after = 0.0
        self._stopped_short = False
        self._leg_speed = params.reach_speed_m_s
        self._carry_t0 = 0.0
        self._offset_seen = -1.0
        self._silent_noted = False
        self._lost_x_hat = math.nan
        self._release_pos = np.asarray(know.place_pos, float)
        self._release_p = params.hold_prior
        self._at_release = False
        self._rim_tries = 0
        self._rim_lift = False
        self._rim_centre = None
        self._place_goal = None
        self.twitch = TwitchMonitor(params, reaction_s)
        self.drift = DriftMonitor(params)
        self.effort = EffortMonitor(params)
        #: what the participant decided and why, as (t, event, detail): for diagnosis
        self.events: list = []
        #: every grasp verdict as (t, verdict, wrist position, felt location x̂, p(held))
        self.grasps: list = []
        self._clatter_heard = False
        self._new_belief(first=True)

    # -- beliefs ----------------------------------------------------------------------------
    @property
    def heard_speed_m_s(self) -> float:
        """The finger speed as the person heard it in the last period (m/s, + closing)."""
        return self._heard_v

    @property
    def heard_travel_m(self) -> float:
        """The closing travel heard since the current closure began (m)."""
        return self._travel

    def felt_position(self, pr: Proprioception) -> np.ndarray:
        """Where the person feels the wrist (proprioception with its error)."""
        return np.asarray(pr.wrist_pos, float) + self._proprio_err

    def _new_belief(self, first: bool = False, at=None) -> None:
        """Draw where the object is believed to be (memory-guided reach with error); ``at``:
        the felt wrist position where the participant let go of it (remembered by
        proprioception, ``release_sd_m``)."""
        p, k, m = self.p, self.k, self.rngs.memory
        reach = np.asarray(k.grasp_pos) - np.asarray(k.home_pos)
        dist = float(np.linalg.norm(reach[:2]))
        e = self._err
        along = e * (p.bias_along_m + m.normal(0.0, p.sd_along_frac * dist))
        side = e * (p.bias_lateral_m + dist * math.tan(math.radians(m.normal(0.0,
                                                                              p.sd_lateral_deg))))
        up = e * m.normal(0.0, p.sd_height_m)
        #: how far off sideways the person knows the object may be (m): the reach's lateral
        #: error, proprioception and what practice left unknown of the aim
        self._where_sd_m = math.hypot(e * dist * math.tan(math.radians(p.sd_lateral_deg)),
                                      p.proprio_sd_m, p.aim_prior_sd_m)
        u = reach[:2] / max(dist, 1e-9)
        u3 = np.array([u[0], u[1], 0.0])
        v3 = np.array([-u[1], u[0], 0.0])
        self.belief = self.first_aim + along * u3 + side * v3 + up * np.array([0, 0, 1.0])
        if first:
            self.first_belief = self.belief.copy()
            self.where.only("start", self.belief)
        self._at_release = at is not None
        if at is not None:
            self.belief = np.asarray(at, float) + e * m.normal(0.0, p.release_sd_m, 3) * np.array(
                [1.0, 1.0, p.release_sd_z_frac])
        self._yaw = e * math.radians(m.normal(0.0, p.sd_yaw_deg))
        self._grasp_quat = _quat_yaw(np.asarray(k.grasp_quat, float), self._yaw)
        self.search_offsets = self._search_pattern()
        self.n_search = 0
        self._bin_shift = np.asarray(k.place_pos, float) - np.asarray(k.grasp_pos, float)
        self._remember_end_bin()

    def _remember_end_bin(self) -> None:
        """Draw the remembered end-bin position (memory error, smaller in height)."""
        self._place_err = self._err * self.rngs.memory.normal(0.0, self.p.place_sd_m, 3) \
            * np.array([1.0, 1.0, self.p.place_sd_z_frac])
        self.place_belief = np.asarray(self.k.place_pos, float) + self._place_err

    @property
    def first_aim(self) -> np.ndarray:
        """The error-free aim of this trial: the practised grasp pose plus what was learned."""
        return np.asarray(self.k.grasp_pos, float) + self._aim

    def _search_pattern(self) -> list:
        """Offsets (lateral, along the approach) tried in turn when nothing is found: deeper
        first (a memory-guided reach mostly undershoots, and the grasp window along the approach
        is narrow against ±4 cm sideways)."""
        st = self.p.search_step_m
        pat = []
        for ring in range(1, self.p.search_rings + 1):
            pat.append((0.0, ring * st))
            for sgn in (1, -1):
                pat.append((sgn * ring * st, ring * st * self.p.search_side_depth_frac))
        return pat

    def _go_to_site(self, name: str) -> None:
        """Search at a hypothesis of :attr:`where` from now on."""
        self._site = name
        if name == "start":
            self._new_belief()
        else:
            self._new_belief(at=self.where.sites[name][0])

    # -- motion -----------------------------------------------------------------------------
    def _move(self, t: float, goal: np.ndarray, speed: float, quat=None) -> None:
        """A min-jerk movement to ``goal`` whose endpoint carries signal-dependent noise."""
        start = self._target.copy()
        goal = np.asarray(goal, float)
        d = float(np.linalg.norm(goal - start))
        if self.p.motor_endpoint_cv > 0 and d > 0:
            goal = goal + self.rngs.motor.normal(0.0, self.p.motor_endpoint_cv * d, 3)
        dur = max(self.p.min_move_s, _MIN_JERK_PEAK * d / max(speed, _SLOW_M_S))
        # the endpoints as Python floats: the target per period in the same IEEE operations as
        # numpy's element-wise ones, without a small array per operation
        self._seg = (start.tolist(), goal.tolist(), t, dur)
        if quat is not None:
            self._quat = np.asarray(quat, float)

    def _seg_update(self, t: float) -> bool:
        if self._seg is None:
            return True
        p0, p1, t0, dur = self._seg
        s = (t - t0) / dur
        m = min_jerk(s)
        a0, a1, a2 = p0
        b0, b1, b2 = p1
        self._target = np.array([a0 + (b0 - a0) * m, a1 + (b1 - a1) * m, a2 + (b2 - a2) * m])
        if s >= 1.0:
            self._seg = None
            return True
        return False

    def _enter(self, phase: Phase, t: float) -> None:
        self.phase = phase
        self.t_phase = t

    def _approach_goal(self) -> np.ndarray:
        off_n, off_a = self._off_now()
        return self.belief + off_n * self._n + off_a * self._a

    def _off_now(self):
        return self.search_offsets[self.n_search % len(self.search_offsets)] \
            if self.n_search > 0 else (0.0, 0.0)

    def _finger_sign(self) -> float:
        return float(np.sign(np.dot(self.k.finger_dir, self._n)) or 1.0)

    def _tap_dir(self) -> np.ndarray:
        """The taps' direction: sideways, toward the thumb's side."""
        return -self._finger_sign() * self._n

    def _stop_here(self, pr: Proprioception, back: float = 0.0) -> None:
        self._seg = None
        self._target = self.felt_position(pr) - back * self._a

    def _start_attempt(self, t: float) -> None:
        """Reach to the pre-grasp point of the current search position."""
        self._taps = 0
        self._touches = []
        self._centring = False
        self._sweep_after_return = False
        self._alt_shift = None
        g = self._approach_goal()
        pre = g - self.p.back_off_m * self._a + np.array([0.0, 0.0, self.p.pregrasp_raise_m])
        speed = self.p.reach_speed_m_s if self.n_search == 0 else self.p.explore_speed_m_s
        self._legs = []
        if (np.linalg.norm(pre[:2] - self._target[:2]) > self.p.over_walls_far_m
                and self._target[2] < pre[2] + 0.5 * self.p.over_walls_clear_m):
            # a long way (to the other bin) from down among the bins: over their walls, then
            # down to the pre-grasp point
            up = max(self._target[2], pre[2]) + self.p.over_walls_clear_m
            self._legs = [np.array([pre[0], pre[1], up]), pre]
            pre = np.array([self._target[0], self._target[1], up])
        self._move(t, pre, speed, self._grasp_quat)
        self._leg_speed = speed
        self._enter(Phase.REACH, t)

    def _failed(self, t: float, count: bool = True, missed: bool = True) -> None:
        """An attempt found nothing: the next search position (or the next likelier site).
        ``missed=False``: it found where the object is, out of the hand's reach from here."""
        self.n_attempts += 1
        if count:
            self.boost_until = t + self.p.look_away_boost_s
        self.n_search += 1
        site = self.where.missed(self._site) if missed else self._site
        if site != self._site:
            self.events.append((t, "search elsewhere", site))
            self._go_to_site(site)
        elif self.n_search > self.p.search_max:
            self._new_belief()
        back = self._target - self.p.back_off_m * self._a + np.array([0.0, 0.0,
                                                                      self.p.pregrasp_raise_m])
        self._move(t, back, self.p.explore_speed_m_s)
        self._enter(Phase.BACKOFF, t)

    def _open_then_fail(self, t: float, count: bool = True) -> None:
        self._opening_until = t + self.p.open_time_s
        self._failed(t, count=count)

    def _begin_close(self, t: float) -> None:
        self._seg = None
        self._stall_t = -1.0
        self._stall_after = t
        self._stopped_short = False
        self._travel = 0.0
        self._heard_gain = self._new_heard_gain()
        self.cues.stall = False
        self._enter(Phase.CLOSE, t)

    def _hear_noise(self) -> float:
        i = self._hear_i
        if i == _HEAR_BLOCK:
            self._hear_z = self.rngs.hearing.standard_normal(_HEAR_BLOCK).tolist()
            i = 0
        self._hear_i = i + 1
        return self._hear_z[i]

    def _new_heard_gain(self) -> float:
        # how fast the motor sounds to this person, this closure: the travel's estimate by ear
        # (duration × speed) is off by a factor of CV travel_noise
        return max(self.p.heard_gain_min, 1.0 + self.p.travel_noise * self._hear_noise())

    def _shift_next(self, d_n: float, d_a: float, relative: bool = False) -> None:
        """Make the next search position a shift (lateral d_n, along the approach d_a) of the
        current one (relative) or of the believed object position."""
        base = self._off_now() if relative else (0.0, 0.0)
        self.search_offsets.insert(self.n_search + 1 if self.n_search else 1,
                                   (base[0] + d_n, base[1] + d_a))

    def _go_rezero(self, t: float, ph: Phase) -> None:
        """Lift clear of the bins and go to the re-zero position (REZERO)."""
        self.drift.reset()
        self._after_rezero = ph
        self._move(t, self._target + np.array([0.0, 0.0, self.p.retract_m]), self.p.reach_speed_m_s)
        self._rezero_leg = 0
        self._enter(Phase.REZERO, t)

    # -- gaze ------------------------------------------------------------------------------
    def _gaze(self, t: float, dt: float) -> bool:
        if self.vision:
            return False
        if t < self.glance_until:
            return False
        p, g = self.p, self.rngs.gaze
        rate = p.look_away_rate_hz * (p.look_away_boost if t < self.boost_until else 1.0)
        if g.random() < rate * dt:
            self.glance_until = t + g.gamma(p.glance_shape, p.glance_mean_s / p.glance_shape)
            return False
        return True

    # -- one period ------------------------------------------------------------------------
    def step(self, pr: Proprioception, tp: TactorPercept | None, trial_over: bool) -> Action:
        n = self._notice(pr, tp)
        t, p = n.t, self.p
        ph = self.phase
        if trial_over:
            self._enter(Phase.DONE, t)
        elif n.clatter and ph != Phase.DONE:
            # the object hit the floor: out of reach for the rest of the trial (the
            # experimenter puts it back for the next one); let go, lift the hand clear, rest
            self.events.append((t, "heard it fall", ph.name))
            self._held = False
            self._opening_until = t + p.open_time_s
            self._move(t, self._target + np.array([0.0, 0.0, p.retract_m]), p.reach_speed_m_s)
            self._enter(Phase.DONE, t)
        reopen, keep_opening = self._monitor(n, pr)
        self._s_f = self._s_x = 0.0
        self._rezero_now = False
        self._keep_opening = keep_opening
        self._HANDLERS[self.phase](self, n, pr)
        return self._act(n, reopen)

    def _notice(self, pr: Proprioception, tp: TactorPercept | None) -> Notice:
        t = pr.t
        dt = t - self._last_t if t > self._last_t else self.p.period_s
        self._last_t = t
        # the motor's sound stops while flexing: a stall, or the over-grasp reflex easing it off
        # (only once the fingers have moved, and for ``quiet_s``: a brief pause is not a stall)
        closing = self.phase == Phase.CLOSE
        v = pr.finger_speed_m_s
        if v != 0.0:
            # the finger speed as heard in the motor's sound: the closure's gain, times a
            # Weber noise of the sound each period (a silent motor is heard silent)
            v *= self._heard_gain * (1.0 + self.p.heard_speed_cv * self._hear_noise())
        self._heard_v = v
        quiet = pr.stalled or (closing and abs(v) < self.p.motor_quiet_m_s)
        self._quiet = self._quiet + dt if quiet else 0.0
        stopped = ((not closing or self._travel > self.p.moved_m)
                   and self._quiet >= self.p.quiet_s)
        self.cues.update(t, stopped, pr.wrist_force_n)
        done = self._seg_update(t)
        if v > 0:
            self._travel += v * dt                # the closing heard
        clatter = bool(pr.heard_fall) and not self._clatter_heard
        self._clatter_heard = self._clatter_heard or bool(pr.heard_fall)
        felt = tp is not None and tp.felt
        return Notice(t, dt, done, felt, tp.side if felt else 0, tp, clatter)

    def _monitor(self, n: Notice, pr: Proprioception) -> tuple[bool, bool]:
        """The monitors of a hand that does not obey; may send the participant to re-zero.
        Returns (reopen now, keep opening)."""
        t, p, ph = n.t, self.p, self.phase
        speed = self._heard_v
        idle = ph in _IDLE_PHASES and t - self._last_intent_t > p.intent_settle_s
        self.drift.update(n.dt, idle, ph in _AT_REST_OPEN, speed)
        open_phase = ph in _OPEN_PHASES
        open_idle = (open_phase and not self._held and not self.twitch.reopening(t)
                     and t - self._last_close_t > p.close_settle_s)
        tp = n.tp
        touched_t = max(self.cues.push_t, tp.onset_t if tp is not None else -1.0)
        reopen, answered, again = self.twitch.update(
            t, open_phase, open_idle, speed, self.effort.opening_heard, self.effort.open_for,
            self.events, ph, touched_t)
        if answered:
            self.drift.unintended_m = 0.0
        keeps_opening = ph in _OPENING_PHASES
        in_open, closing = ph == Phase.OPEN, ph == Phase.CLOSE
        opening = (keeps_opening and self._opening_until > t) or reopen or in_open
        silent = not pr.stalled and abs(speed) < p.still_m_s
        silent_closing = (closing and self._stall_t < 0 and silent and not n.felt
                          and (self._travel < p.moved_m or self._stopped_short))
        keep, (stuck_open, stuck_close) = self.effort.update(
            n.dt, opening, closing, silent_closing, self._travel, speed)
        if keep and keeps_opening:
            self._opening_until = max(self._opening_until, t + _KEEP_PERIODS * p.period_s)
        stuck = ((stuck_open and not in_open) or stuck_close) and self.rezeros == 0
        answering = self.twitch.answering or self.twitch.reopening(t)
        moving = ((self.drift.moving(answering) or again)
                  and self.rezeros < p.max_rezeros)
        if (moving or stuck) and ph not in (Phase.REZERO, Phase.DONE) and not self._held:
            why = ("moves by itself" if moving else
                   "does not close" if ph == Phase.CLOSE else "does not open")
            self.events.append((t, "re-zero", f"{ph.name}: {why}"))
            self._go_rezero(t, ph)
        return reopen and self.phase in _OPEN_PHASES, keep

    def _act(self, n: Notice, reopen: bool) -> Action:
        p, t = self.p, n.t
        s_f, s_x = self._s_f, self._s_x
        if reopen and s_f == 0.0:
            s_x = max(s_x, p.open_s)
        if s_f > 0:
            self._last_close_t = t
        if s_f > 0 or s_x > 0:
            self._last_intent_t = t
            noise = 1.0 + p.command_cv * self.rngs.motor.standard_normal()
            s_f *= noise
            s_x *= noise
        a_f, a_x = self.intent_for_s(s_f, s_x)
        ef, ex = self.effort.effort_f, self.effort.effort_x
        if s_f > 0 and ef > 0:
            a_f += (1.0 - a_f) * ef
        if s_x > 0 and ex > 0:
            a_x += (1.0 - a_x) * ex
        return Action(self._target - self._proprio_err, self._quat.copy(), a_f, a_x,
                      gaze_on_target=self._gaze(t, n.dt), rezero=self._rezero_now)

    # -- the phase handlers ----------------------------------------------------------------
    def _opening(self, t: float) -> None:
        if self._opening_until > t:
            self._s_x = self.p.open_s

    def _on_start(self, n: Notice, pr: Proprioception) -> None:
        if n.t >= self.p.start_delay_s:
            self._start_attempt(n.t)

    def _on_reach(self, n: Notice, pr: Proprioception) -> None:
        self._opening(n.t)             # a hand that closed by itself before a re-zero: open it
        if n.done and self._legs:
            self._move(n.t, self._legs.pop(0), self._leg_speed)
        elif n.done:
            goal = self._approach_goal() + self.p.overshoot_m * self._a
            self._move(n.t, goal, self.p.approach_speed_m_s)
            self._enter(Phase.APPROACH, n.t)

    def _touched(self, n: Notice, since: float) -> bool:
        """A touch perceived: the palmar vibration, or a push felt at the wrist."""
        return (n.felt and n.side == 1) or self.cues.push_t > since

    def _on_approach(self, n: Notice, pr: Proprioception) -> None:
        t, p = n.t, self.p
        if n.felt and n.side == 2:
            # the back of the fingers on the object: it is beyond the fingers
            self.events.append((t, "dorsal touch", "back off"))
            self._shift_next(p.dorsal_shift_m * self._finger_sign(), 0.0)
            self._failed(t)
        elif self._touched(n, self.t_phase) or n.done:
            # a touch stops the approach (or it ended): feel for the object with the fingers
            if not n.done:
                self._touches.append(self.felt_position(pr))
                self._stop_here(pr)
            if p.explore_taps > 0:
                self._tap(t)
            else:
                self._begin_close(t)

    def _finger_reach_m(self) -> float:
        """How far the open hand moves sideways, toward the thumb's side, for its fingers'
        palmar face to meet an object that sits where a good grasp has it (against the thumb
        pad): the distance the fingers close onto the object (``travel_hold_m``, known from
        practice) plus ``tap_push_m``."""
        return self.p.travel_hold_m + self.p.tap_push_m

    def _tap(self, t: float) -> None:
        """Haptic exploration (serial touching, van Polanen et al. 2014; lateral motion,
        Lederman & Klatzky 1987): from where the approach stopped (the tap's home) the open
        hand moves sideways toward the thumb's side until a touch is felt, or by the finger
        reach — the fingers' palmar face meets an object between fingers and thumb — and back;
        ``explore_taps`` times, then it closes at home."""
        self._taps += 1
        self._probe_path.clear()
        if self._taps == 1:
            self._tap_home = self._target.copy()
            self._approach_touched = len(self._touches)
        self._tap_out = True
        self._t_touch = t
        self._reach_end = -1.0
        self._move(t, self._tap_home - self._finger_sign() * self._finger_reach_m() * self._n,
                   self.p.explore_speed_m_s)
        self._enter(Phase.PROBE, t)

    def _touch_then(self, pr: Proprioception, felt_now: bool, t: float) -> np.ndarray:
        """Where the hand was when it touched: the felt position less the movement made
        during the percept's delay (the person knows their own movement)."""
        delay = self._reaction if felt_now else self.cues.p.wrist_delay_s
        then = self._probe_path[0][1]
        for tq, q in self._probe_path:
            if tq > t - delay:
                break
            then = q
        return self.felt_position(pr) - (self._target - then)

    def _feel_along(self, n: Notice, pr: Proprioception):
        """One period of a sideways movement of the open hand (a tap or a sweep) that feels
        for the object. Returns where the hand touched (or None), and whether the movement is
        over (a touch, or a reaction time after its end)."""
        t = n.t
        felt_now = n.felt and n.tp.onset_t > self._t_touch      # a new vibration
        touched = felt_now or self.cues.push_t > self._t_touch
        self._probe_path.append((t, self._target))
        if n.done and self._reach_end < 0:
            self._reach_end = t         # at the end of the reach: feel for a reaction time
        waited = self._reach_end >= 0 and t - self._reach_end >= self._reaction
        if not touched:
            return None, waited
        at = self._touch_then(pr, felt_now, t)
        self._stop_here(pr)
        return at, True

    def _on_probe(self, n: Notice, pr: Proprioception) -> None:
        t, p = n.t, self.p
        if self._tap_out:
            at, over = self._feel_along(n, pr)
            if not over:
                if t - self.t_phase > p.touch_wait_s:
                    self._close_at_home(t)             # a tap that never ends
                return
            # the fingers felt the object (or nothing, all the reach): back to the tap's home
            if at is not None:
                self._touches.append(at)
            self._tap_out = False
            self._move(t, self._tap_home, p.explore_speed_m_s)
            if (at is None and self._taps == 1 and self.trusts_cue
                    and not self.hand.between_after_silent_tap() > p.criterion):
                # the first tap's whole finger reach and no vibration, from a tactor trusted:
                # nothing lies between fingers and thumb here; the object may be beyond the
                # fingers: back home, then sweep that way
                self.events.append((t, "tap", "nothing between"))
                if p.sweep_m > 0.0:
                    self._sweep_after_return = True
                else:
                    self._nothing_here(t)
        elif self._sweep_after_return and n.done:
            self._sweep_after_return = False
            self._sweep(t, between=False)
        elif self._centring and n.done:
            self._centring = False
            self._begin_close(t)          # where the taps put the object between the fingers
        elif n.done:
            # the person's number of taps, felt or not (a silent brush is no evidence to a
            # person whose tactor never vibrated), then centre on what they touched and close
            if self._taps < p.explore_taps:
                self._tap(t)
            else:
                moved = self._centre_on_touches(t)
                if self.phase != Phase.PROBE:
                    pass                            # it lies out of reach: a new attempt
                elif moved is None and p.sweep_m > 0.0:
                    self._sweep(t, between=True)    # the taps met nothing: sweep the other way
                elif moved:
                    self._centring = True
                else:                     # (or no touch said where, and no sweep)
                    self._begin_close(t)  # at home: where the approach stopped (or its end)
        elif t - self.t_phase > p.touch_wait_s:
            self._close_at_home(t)

    def _close_at_home(self, t: float) -> None:
        """The exploration took too long: back at the tap's home at once, and close."""
        self._seg = None
        self._target = self._tap_home.copy()
        self._begin_close(t)

    def _sweep(self, t: float, between: bool) -> None:
        """Haptic exploration the other way (a sweep of the open hand, Lederman & Klatzky
        1987): from the tap's home toward the fingers' side by ``sweep_m``, feeling for the
        object with the back of the fingers (it lies beyond them) or, if it may lie between
        fingers and thumb (``between``), with the thumb's pad."""
        self._probe_path.clear()
        self._sweep_between = between
        self._tap_out = True
        self._t_touch = t
        self._reach_end = -1.0
        self._move(t, self._tap_home + self._finger_sign() * self.p.sweep_m * self._n,
                   self.p.explore_speed_m_s)
        self._enter(Phase.SWEEP, t)

    def _on_sweep(self, n: Notice, pr: Proprioception) -> None:
        t, p = n.t, self.p
        if self._centring:
            if n.done:
                self._centring = False
                self._begin_close(t)
            return
        at, over = self._feel_along(n, pr)
        if not over:
            return
        self._tap_out = False
        u = self._tap_dir()
        e = float(np.dot(self._tap_home - at, u)) if at is not None else 0.0
        if e > p.tap_centre_min_m:
            # a touch after the hand moved e toward the fingers' side: the thumb's pad on an
            # object between (it sits e nearer the fingers than a good grasp has it), or the
            # back of the fingers on one beyond them; after a silent tap, the silence weighs
            # against "between" as much as the tactor is trusted
            e_hat = e * (1.0 + p.tap_distance_cv * self.rngs.senses.standard_normal())
            beyond = e_hat + self.k.object_diameter_m + p.tap_hold_m + p.finger_width_m
            silence = 1.0 if self._sweep_between else self.hand.silent_tap_likelihood()
            self.events.append((t, "sweep", f"touch at {e * 100:.1f} cm"))
            self._centre(t, ((e_hat, silence, True), (beyond, 1.0, False)))
        elif self._sweep_between:
            self._move(t, self._tap_home, p.explore_speed_m_s)   # nothing: close at home
            self._centring = True
        else:
            self._nothing_here(t)      # nothing between the fingers, nothing beyond them

    def _nothing_here(self, t: float) -> None:
        """Nothing between fingers and thumb here: if a touch stopped the approach, what it
        touched is beyond the thumb and the next attempt goes that way; else the next search
        position."""
        if self._approach_touched:
            self._shift_next(-self.p.dorsal_shift_m * self._finger_sign(), 0.0, relative=True)
        self._failed(t)

    def _centre(self, t: float, readings) -> None:
        """The touches' readings as (shift, likelihood, inside): shifts of the hand against the
        taps' direction that put the object where a good grasp has it, the likelihood of what
        else was perceived under each, and whether the object then lies between fingers and
        thumb. The likeliest — likelihood × a Gaussian of the shift, SD the person's
        uncertainty of where the object is sideways (their lateral reach error,
        proprioception, the aim's prior) — is taken. Inside the hand: the hand moves by it and
        closes, and the object is believed there. Outside: the hand backs off and the next
        attempt goes there (sliding sideways would push the object). The runner-up is kept,
        with its odds against the taken one: tried next if the closure is empty and a miss
        there (``miss_likelihood``) makes it the likelier."""
        u = self._tap_dir()
        sd = self._where_sd_m
        scored = sorted(((x, w * math.exp(-0.5 * (x / sd) ** 2), inside)
                         for x, w, inside in readings), key=lambda r: -r[1])
        shift, w0, inside = scored[0]
        self._alt_shift = None
        if not inside:
            self.events.append((t, "outside", f"{shift * 100:.1f} cm"))
            self._shift_next(self._finger_sign() * shift, 0.0, relative=True)
            self._failed(t, count=False, missed=False)
            return
        if len(scored) > 1 and w0 > 0.0 and scored[1][1] / w0 > self.p.miss_likelihood:
            self._alt_shift = scored[1][0] - shift
        reach = self._finger_reach_m()
        shift = min(reach, max(-reach, shift))
        self.belief = self.belief - shift * u
        self.where.moved(self._site, -shift * u)
        self._move(t, self._tap_home - shift * u, self.p.explore_speed_m_s)
        self._centring = True

    def _centre_on_touches(self, t: float):
        """Where the taps touched says where the object is: a tap moves the open hand sideways
        toward the thumb's side, so the fingers met the object after a felt distance d̂ (the
        movement's distance as a person feels it, ``tap_distance_cv``); from a good grasp pose
        they meet it after ``tap_hold_m`` (known from practice). Or the thumb's back met an
        object beyond the thumb, ``thumb_width_m`` + its diameter past the good pose. Returns
        None if no touch says where, False if the likelier reading is within
        ``tap_centre_min_m`` of here, else True (the hand moves there, or backs off to
        approach it anew, :meth:`_centre`)."""
        u = self._tap_dir()
        # a touch felt as the tap began (the approach's own contact) says nothing of where the
        # fingers meet the object
        d = [float(np.dot(np.asarray(f) - self._tap_home, u))
             for f in self._touches[self._approach_touched:]]
        d = [x for x in d if x > self.p.tap_centre_min_m]
        if not d:
            return None
        g = self.rngs.senses
        d_hat = [x * (1.0 + self.p.tap_distance_cv * g.standard_normal()) for x in d]
        m = sum(d_hat) / len(d_hat)
        fingers = self.p.tap_hold_m - m
        thumb = -(m + self.p.thumb_width_m + self.k.object_diameter_m)
        self.events.append((t, "centre", f"{len(d)} touches at {sum(d) / len(d) * 100:.1f} cm, "
                                         f"shift {fingers * 100:.1f} cm"))
        if abs(fingers) < self.p.tap_centre_min_m and abs(fingers) <= abs(thumb):
            return False
        self._centre(t, ((fingers, 1.0, True), (thumb, 1.0, False)))
        return True

    def _closure_verdict(self, n: Notice) -> str:
        """hold, deeper, shallower, outside or empty: the belief after the closure."""
        p, k, tp = self.p, self.k, n.tp
        tactor = 0 if not n.felt else (2 if n.side == 2 else 1)
        self.hand.closure(self._travel, tactor)
        if not self.hand.holds():
            return "outside" if tactor == 2 else "empty"
        if (tactor == 1 and n.side == 1 and self.n_adjust < p.max_adjust
                and math.isfinite(tp.x_hat)):
            if tp.x_hat > p.x_good + p.x_deeper:
                self.n_adjust += 1
                return "deeper"
            if tp.x_hat < p.x_good - p.x_tolerance:
                self.n_adjust += 1
                return "shallower"
        return "hold"

    def _on_close(self, n: Notice, pr: Proprioception) -> None:
        t, p, k, tp = n.t, self.p, self.k, n.tp
        self._s_f = p.close_s
        stall_seen = self.cues.stall_t > self._stall_after or (tp is not None and tp.grasp)
        if (stall_seen and self._stall_t < 0 and not n.felt
                and self._travel < p.short_travel_frac * p.travel_hold_m):
            # the motor stopped after far less travel than a closure on the object: the hand
            # stopped short (weak, or blocked), it has not closed: squeeze on, harder
            if not self._stopped_short:
                self.events.append((t, "stopped short", f"{self._travel * 100:.1f} cm"))
            self._stopped_short = True
            self._stall_after = self.cues.stall_t
        elif stall_seen and self._stall_t < 0:
            self._stall_t = t
        if self._stall_t >= 0 and t - self._stall_t >= p.close_hold_s:
            self._s_f = 0.0
        # a vibration felt but its side not yet told, or one expected (the cue learned) and not
        # yet felt: wait for it, a reaction time and the side's integration
        wait = p.close_hold_s
        if (n.felt and not n.side) or (not n.felt and self.cue_trust > p.cue_expect_trust):
            wait += self._reaction + p.side_wait_s
        if self._stall_t >= 0 and t - self._stall_t >= wait:
            verdict = self._closure_verdict(n)
            x_hat = tp.x_hat if (tp is not None and n.felt) else math.nan
            self.events.append((t, "verdict", verdict))
            self.grasps.append((t, verdict, np.asarray(pr.wrist_pos, float).copy(), x_hat,
                                self.hand.p_hold))
            if verdict != "empty":
                self._alt_shift = None         # the object was there, or not in reach
            if verdict == "hold":
                self._grasp_held(n, pr, x_hat)
            elif verdict in ("deeper", "shallower"):
                # felt where the object touches the fingers: adjust and grasp again without
                # letting go of the place (half the offset when going shallower: a deep grasp
                # still holds)
                sgn = 1.0 if verdict == "deeper" else -p.location_hedge
                d = sgn * max(p.adjust_min_m, abs(x_hat - p.x_good) * k.finger_length_m)
                self._opening_until = t + p.adjust_open_frac * p.open_time_s
                self._move(t + p.adjust_delay_s, self._target + d * self._a,
                           p.approach_speed_m_s)
                self._enter(Phase.ADJUST, t)
            elif verdict == "outside":
                self._shift_next(p.dorsal_shift_m * self._finger_sign(), 0.0, relative=True)
                self._open_then_fail(t)
            else:
                if self._alt_shift is not None:
                    # closed on nothing where the touches' likelier reading put the object:
                    # the next attempt goes where their other reading puts it
                    self.events.append((t, "other reading", f"{self._alt_shift * 100:.1f} cm"))
                    self._shift_next(self._finger_sign() * self._alt_shift, 0.0, relative=True)
                    self._alt_shift = None
                self._open_then_fail(t)
        elif (t - self.t_phase > p.close_give_up_s and self._travel < p.moved_m and not self._held
              and self.rezeros == 0):
            # closing a long time and the fingers never moved: the hand does not obey
            self.events.append((t, "re-zero", "CLOSE: does not close"))
            self._go_rezero(t, Phase.CLOSE)
        elif t - self.t_phase > p.close_give_up_s:
            self.events.append((t, "verdict", "nothing noticed"))
            self._open_then_fail(t)

    def _grasp_held(self, n: Notice, pr: Proprioception, x_hat: float) -> None:
        """Taken as held: remember the grasp's lesson, lift and carry it."""
        t, p, k = n.t, self.p, self.k
        self._held = True
        self._carry_t0 = t
        self._offset_seen = n.tp.offset_t if n.tp is not None else -1.0
        self._silent_noted = n.felt
        self._lost_x_hat = x_hat
        self.cue_experience[0 if n.felt else 1] += 1
        if not self._at_release:
            # where the good grasp pose was, as far as the participant can tell: with a felt
            # location, here corrected by it (x̂ above x_good: too shallow by (x̂ − x_good)·L);
            # without, here less the approach's deliberate overshoot
            g = self.felt_position(pr)
            if math.isfinite(x_hat):
                g = g + (x_hat - p.x_good) * k.finger_length_m * self._a
                sd = self._location_sd(x_hat)
            else:
                g = g - p.overshoot_m * self._a
                sd = p.lesson_window_sd_m
            self._grasp_candidate = (g, math.hypot(sd, p.proprio_sd_m))
        self._load_ref = None
        if self._at_release:
            self._remember_end_bin()      # picked up again beside the end bin: a fresh memory
        else:
            self.place_belief = self.felt_position(pr) + self._bin_shift + self._place_err
        self._move(t, self._target + np.array([0.0, 0.0, p.lift_m]), p.transport_speed_m_s)
        self._enter(Phase.LIFT, t)

    def _location_sd(self, x_hat: float) -> float:
        """SD (m along the approach) of a felt location x̂: the intensity's Weber noise through
        x = 1 − (I/A)², |dx/dlnI| = 2(1 − x)."""
        w = self.cues.p.jnd_intensity_db / 20.0 * math.log(10.0)
        return max(self.p.location_sd_min_m, 2.0 * (1.0 - x_hat) * w * self.k.finger_length_m)

    def _on_adjust(self, n: Notice, pr: Proprioception) -> None:
        self._opening(n.t)
        if self._opening_until <= n.t and n.done:
            self._begin_close(n.t)

    def _on_backoff(self, n: Notice, pr: Proprioception) -> None:
        self._opening(n.t)
        if n.done and self._opening_until <= n.t:
            self._start_attempt(n.t)

    def _on_done(self, n: Notice, pr: Proprioception) -> None:
        self._opening(n.t)

    def _lost(self, n: Notice, pr: Proprioception) -> bool:
        """Has the object been lost from the hand (as the participant perceives it)?"""
        t = n.t
        tp = n.tp
        if not n.felt and tp is not None:
            # the vibration stopped, or nothing has vibrated 0.3 s into the carry: as much as
            # the cue is trusted, evidence of an empty hand
            news = tp.offset_t > self._offset_seen
            if news or (not self._silent_noted and t - self._carry_t0 > self.p.carry_settle_s):
                self._offset_seen = max(self._offset_seen, tp.offset_t)
                self._silent_noted = True
                if self.trusts_cue and not self.hand.vibration_lost() > self.p.criterion:
                    return True
        if self.phase not in (Phase.LIFT, Phase.TRANSPORT):
            self.hand.forget_load()
            return False
        fz = _wrist_fz(pr)
        if self._load_ref is None:
            self._load_ref = [fz, fz, t]
            return False
        slow, fast, t0 = self._load_ref
        slow += self.p.period_s / self.p.load_slow_s * (fz - slow)   # the load one is used to
        fast += self.p.period_s / self.p.load_fast_s * (fz - fast)   # what is felt now
        self._load_ref = [slow, fast, t0]
        if t - t0 <= self.p.carry_settle_s:
            return False
        # how much lighter the hand feels than a moment ago (wrist_force_n is the hand's pull
        # on the arm, −z down): evidence that the object's weight is gone
        sd = self.p.load_sd_frac * self.cues.p.wrist_force_threshold_n
        return not self.hand.carry_load(fast - slow, self.k.object_weight_n, sd) > self.p.criterion

    def _after_drop(self, t: float) -> None:
        """Re-grasp after a drop: the object fell near where the hand is."""
        p, k = self.p, self.k
        self.boost_until = t + p.look_away_boost_s
        self.n_attempts += 1
        self._opening_until = t + p.open_time_s
        if self.phase in (Phase.TRANSPORT, Phase.LOWER):
            # lost on the way: it fell near where the hand is, feel for it there
            at = np.asarray(self._target, float).copy()
            at[2] = float(k.grasp_pos[2])
            self.where.only("dropped", at)
            self._site = "dropped"
            self._new_belief(at=at)
        else:
            # lost while lifting: it fell back where it was grasped. A felt location of the
            # lost grasp says which way to move along the fingers; without one the participant
            # tries the next position of the search pattern
            x = self._lost_x_hat
            if math.isfinite(x) and abs(x - p.x_good) > p.lost_x_min:
                self._shift_next(0.0, p.location_hedge * (x - p.x_good) * k.finger_length_m,
                                 relative=True)
            self.n_search += 1
        self._move(t, self._target + np.array([0.0, 0.0, p.drop_raise_m]), p.explore_speed_m_s)
        self._enter(Phase.BACKOFF, t)

    def _on_carry(self, n: Notice, pr: Proprioception) -> None:
        t, p, k, ph = n.t, self.p, self.k, self.phase
        fz = _wrist_fz(pr)
        if ph == Phase.LIFT and -fz > p.stuck_force_n:
            # the arm cannot lift what the hand holds: it is a bin wall, not the object: let
            # go, search on, higher
            self.events.append((t, "stuck", f"LIFT: held fast ({-fz:.0f} N)"))
            self._held = False
            self.belief = self.belief + np.array([0.0, 0.0, p.stuck_raise_m])
            self._stop_here(pr)
            self._open_then_fail(t)
        elif self._lost(n, pr):
            self.events.append((t, "drop felt", ph.name))
            self._held = False
            self._after_drop(t)
        elif n.done and ph == Phase.LIFT:
            self._rim_tries = 0
            self._rim_lift = False
            self._place_goal = self.place_belief.copy()
            self._move(t, self.place_belief + np.array([0.0, 0.0, p.lift_m + p.place_margin_m]),
                       p.transport_speed_m_s)
            self._enter(Phase.TRANSPORT, t)
        elif n.done and self._rim_lift:
            self._rim_lift = False
            g = self._place_goal.copy()
            g[2] = self._target[2]
            self._move(t, g, p.approach_speed_m_s)
        elif n.done:
            goal = self._place_goal - np.array([0.0, 0.0, p.place_margin_m])
            tp = n.tp
            if n.felt and n.side == 1 and math.isfinite(tp.x_hat):
                # the felt contact location says where the object sits along the fingers
                # (hedged: half the felt offset, the estimate is noisy)
                goal = goal + p.location_hedge * (p.x_good - tp.x_hat) * k.finger_length_m * self._a
            self._move(t, goal, p.approach_speed_m_s)
            self._enter(Phase.LOWER, t)

    def _on_lower(self, n: Notice, pr: Proprioception) -> None:
        t, p, k = n.t, self.p, self.k
        if self._lost(n, pr):
            self.events.append((t, "drop felt", self.phase.name))
            self._held = False
            self._after_drop(t)
        elif self.cues.push_t > self.t_phase or n.done:
            # the lowering ends on a touch, or at its planned end (below the believed set-down)
            high = self.felt_position(pr)[2] - self.place_belief[2]
            if high > p.rim_high_m and self._rim_tries < len(_RIM_STEPS):
                # stopped well above the bin's floor: the object stands on the rim, off the
                # opening by more than the clearance (inner half-width less the object's
                # radius) in a direction not known: lift a little and try positions a
                # clearance's width apart (so that together they cover the plane)
                here = self.felt_position(pr)
                if self._rim_tries == 0:
                    self._rim_centre = here.copy()     # where it first stood on the rim
                d = self._bin_shift[:2]
                u = d / np.hypot(*d) if np.hypot(*d) > _TINY_M else self._a[:2]
                v = np.array([-u[1], u[0]])
                step = 2.0 * (k.bin_half_width_m - 0.5 * k.object_diameter_m)
                i, j = _RIM_STEPS[self._rim_tries]
                self.events.append((t, "on the rim", f"{high * 100:.1f} cm high"))
                self._rim_tries += 1
                goal = self._rim_centre[:2] + step * (i * u + j * v)
                self._place_goal = np.array([goal[0], goal[1], self.place_belief[2]])
                self._move(t, here + np.array([0.0, 0.0, p.rim_high_m]), p.approach_speed_m_s)
                self._enter(Phase.TRANSPORT, t)
                self._rim_lift = True
                self._load_ref = None
            else:
                self.events.append((t, "set down", f"{high * 100:.1f} cm high"))
                if self._grasp_candidate is not None and self.hand.holds():
                    g, sd = self._grasp_candidate
                    d = g - np.asarray(self.first_belief, float)
                    d[2] = 0.0
                    self.lesson = Lesson(d, sd)
                self._release_pos = self.felt_position(pr)
                self._release_p = self.hand.p_hold
                self._target = self.felt_position(pr) + np.array([0.0, 0.0, p.release_raise_m])
                self._seg = None
                self._enter(Phase.OPEN, t)

    def _on_open(self, n: Notice, pr: Proprioception) -> None:
        self._s_x = self.p.open_s
        if n.t - self.t_phase >= self.p.open_time_s and not self._keep_opening:
            self._held = False
            self._move(n.t, self._target + np.array([0.0, 0.0, self.p.retract_m]),
                       self.p.transport_speed_m_s)
            self._enter(Phase.RETRACT, n.t)

    def _on_retract(self, n: Notice, pr: Proprioception) -> None:
        if n.done:
            self._enter(Phase.WAIT, n.t)

    def _on_wait(self, n: Notice, pr: Proprioception) -> None:
        t = n.t
        if t - self.t_phase > self.p.wait_s:
            # the experimenter did not end the trial: the object is not in the end bin. Either
            # it was carried and let go beside the bin, or the carry was empty and it is still
            # where it was: search the likelier place (the belief in the hand at the set-down)
            p_carried = self._release_p
            self.where.set({"released": (self._release_pos, p_carried),
                            "start": (self.first_aim, 1.0 - p_carried)})
            site = self.where.best
            self.events.append((t, "not ended", f"search {site} (p = {p_carried:.2f})"))
            self.boost_until = t + self.p.look_away_boost_s
            self._go_to_site(site)
            self._start_attempt(t)

    def _on_rezero(self, n: Notice, pr: Proprioception) -> None:
        t, p = n.t, self.p
        if self._rezero_leg == 0:
            if n.done:
                # lifted clear of the bins: now to the re-zero position behind the plate
                self._rezero_leg = 1
                self._move(t, np.asarray(self.k.rezero_pos, float), p.reach_speed_m_s)
                self.t_phase = t
        elif self._rezero_leg == 1:
            if n.done:
                self._rezero_leg = 2          # arrived: rest (the controller takes the last 1 s)
                self._rest_from = t
        elif (t - self._rest_from >= p.rezero_rest_s
              and t - self.t_phase >= p.rezero_travel_s - p.rezero_settle_s):
            self._rezero_now = True
            self.rezeros += 1
            self._go_to_site(self._site)
            self._start_attempt(t)
            self._opening_until = t + p.rezero_open_delay_s + p.open_time_s

    _HANDLERS = {
        Phase.START: _on_start, Phase.REACH: _on_reach, Phase.APPROACH: _on_approach,
        Phase.PROBE: _on_probe, Phase.SWEEP: _on_sweep, Phase.CLOSE: _on_close,
        Phase.ADJUST: _on_adjust,
        Phase.BACKOFF: _on_backoff, Phase.LIFT: _on_carry, Phase.TRANSPORT: _on_carry,
        Phase.LOWER: _on_lower, Phase.OPEN: _on_open, Phase.RETRACT: _on_retract,
        Phase.WAIT: _on_wait, Phase.REZERO: _on_rezero, Phase.DONE: _on_done,
    }
