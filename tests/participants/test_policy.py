"""The observer's beliefs, decisions and learning, through the public interfaces."""
import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from myotact.bench.geometry import nominal_geometry
from myotact.config import Config
from myotact.participants import Participant, Population
from myotact.participants.policy import (HandBelief, Lesson, ObjectBelief, Phase, PolicyParams,
                                         Proprioception, TaskKnowledge)

KNOW = TaskKnowledge.from_geometry(nominal_geometry())
ROOT = Path(__file__).resolve().parents[2] / "src" / "myotact" / "participants"


def person(seed=0, **policy):
    par = Population().draw("T01", np.random.default_rng(seed))
    if policy:
        par = dataclasses.replace(par, policy=dataclasses.replace(par.policy, **policy))
    p = Participant(par)
    p.learn_calibration({"lower_flexor": 0.01, "upper_flexor": 0.1, "lower_extensor": 0.01,
                         "upper_extensor": 0.1})
    return p


def started(**policy):
    """A person at the start of a trial."""
    p = person(**policy)
    p.begin_trial(KNOW, np.random.default_rng(1), 0)
    return p


def step(p, t, at, speed=0.0, fell=False, amp=0.0):
    """One period: the wrist where the last action sent it, the motor heard at ``speed``."""
    return p.act(Proprioception(t, np.asarray(at, float), np.zeros(3), speed, False,
                                heard_fall=fell), amp, 250.0, 0.0, 1.0 if amp else 0.0)


def run_quiet(p, t0, n, at, **kw):
    acts = []
    for i in range(n):
        a = step(p, t0 + 0.01 * i, at, **kw)
        at = a.wrist_pos
        acts.append(a)
    return acts


def test_no_condition_in_the_participants_code():
    """SYSTEM.md §5: the participant's code never reads the condition — no identifier or
    string names one of the conditions or the word itself (docstrings aside)."""
    for f in ROOT.glob("*.py"):
        tree = ast.parse(f.read_text())
        docs = {id(n.body[0].value) for n in ast.walk(tree)
                if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef))
                and n.body and isinstance(n.body[0], ast.Expr)}
        for node in ast.walk(tree):
            words = []
            if isinstance(node, ast.Name):
                words = [node.id]
            elif isinstance(node, ast.Attribute):
                words = [node.attr]
            elif isinstance(node, ast.arg):
                words = [node.arg]
            elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and id(node) not in docs:
                words = [node.value]
            for w in words:
                low = w.lower().replace("standard_normal", "")   # numpy's N(0, 1) draws
                for name in ("tactile", "standard", "feedback", "reflex", "condition"):
                    assert name not in low, (f.name, w)


def test_policy_params_come_from_the_config():
    """Every field has a config key; the central values are the config's (the old defaults
    disagreed: sd_yaw_deg 8 vs 4, place_sd_m 0.012 vs 0.007)."""
    c = Config.default()
    pp = PolicyParams.from_config(c)
    assert pp.sd_yaw_deg == c.participants.reach_sd_yaw_deg == 4.0
    assert pp.place_sd_m == c.participants.place_sd_m == 0.007
    with pytest.raises(TypeError):
        PolicyParams()                           # no hidden defaults
    c2 = c.replace(participants={"tap_push_m": 0.02, "reopen_s": 0.5, "miss_likelihood": 0.3})
    pp2 = PolicyParams.from_config(c2)
    assert (pp2.tap_push_m, pp2.reopen_s, pp2.miss_likelihood) == (0.02, 0.5, 0.3)
    drawn = Population(c2).draw("P01", np.random.default_rng(0)).policy
    assert drawn.tap_push_m == 0.02 and c.participants.criterion_lo <= drawn.criterion \
        <= c.participants.criterion_hi


def test_the_cohort_of_a_seed_does_not_depend_on_anything_but_the_seed():
    from myotact.participants import draw_cohort
    a = draw_cohort(8, 3)
    b = draw_cohort(4, 3)
    assert [p.params for p in a[:4]] == [p.params for p in b]
    assert a[0].params != draw_cohort(1, 4)[0].params


def test_holding_is_judged_from_the_heard_travel_on_the_right_scale():
    """The closure on the cylinder (4.3 cm heard) is judged held, an empty one (6.1 cm) empty,
    most of the time (the old rule compared with 6.3–9.4 cm and took both as held)."""
    pp = PolicyParams.from_config()
    rng = np.random.default_rng(0)

    def rate(travel):
        hb = HandBelief(pp, trust=0.0)
        return np.mean([hb.closure(travel * (1 + pp.travel_noise * rng.standard_normal()), 0)
                        > pp.criterion for _ in range(2000)])
    assert rate(0.043) > 0.75
    assert rate(0.061) < 0.35


def test_the_tactor_counts_only_as_much_as_it_is_trusted():
    pp = PolicyParams.from_config()
    silent = HandBelief(pp, trust=0.0)
    p0 = silent.closure(0.05, 0)
    assert silent.closure(0.05, 1) == p0 == silent.closure(0.05, 2)   # never felt: no meaning
    trusted = HandBelief(pp, trust=0.9)
    assert trusted.closure(0.05, 1) > p0 > trusted.closure(0.05, 0)
    assert trusted.closure(0.05, 2) < p0


def test_a_silent_tap_says_nothing_between_only_with_a_trusted_tactor():
    """After a finger tap that felt nothing, 'nothing between fingers and thumb' is believed
    only as much as the tactor is trusted: with trust 0 (a tactor that never vibrated) the
    prior stands; trusted, it falls below every person's criterion (U(0.35, 0.65))."""
    pp = PolicyParams.from_config()
    assert HandBelief(pp, trust=0.0).between_after_silent_tap() == pytest.approx(pp.hold_prior)
    trusted = HandBelief(pp, trust=0.9).between_after_silent_tap()
    assert trusted < 0.35 <= pp.criterion


def test_cue_trust_is_learned_from_experience():
    p = person()
    assert p.cue_trust == 0.0
    p.cue_experience = [4, 0]
    assert p.cue_trust == pytest.approx(4 / (4 + p.params.policy.cue_trust_n0))


def test_a_search_that_finds_nothing_moves_to_the_likelier_place():
    ob = ObjectBelief(miss_likelihood=0.5)
    ob.set({"released": ((0.1, 0, 0), 0.7), "start": ((0, 0, 0), 0.3)})
    assert ob.best == "released"
    assert ob.missed("released") == "released"        # 0.35 vs 0.3
    assert ob.missed("released") == "start"           # 0.175 vs 0.3


def test_search_goes_deeper_first():
    p = started()
    pat = p.policy.search_offsets
    lateral, along = pat[0]
    assert lateral == 0.0 and along > 0.01
    firsts = [pat[3 * k][1] for k in range(4)]
    assert firsts == sorted(firsts) and firsts[-1] > 3 * firsts[0]


def test_the_aim_is_learned_by_a_kalman_gain_that_follows_the_lesson_noise():
    """K = P / (P + R): a precise lesson teaches more than a noisy one; the same rule for
    everyone, whatever the lesson came from."""
    out = {}
    for sd in (0.005, 0.03):
        p = started()
        pol = p.policy
        p0 = p.aim_var_m2
        pol.lesson = Lesson(np.array([0.02, -0.01, 0.0]), sd)
        p.end_trial(success=False)
        pp = p.params.policy
        prior = p0 + pp.aim_process_sd_m ** 2
        reach = np.linalg.norm((np.asarray(KNOW.grasp_pos) - KNOW.home_pos)[:2])
        gain = prior / (prior + sd ** 2 + (pp.sd_along_frac * reach) ** 2)
        np.testing.assert_allclose(p.aim_correction, gain * np.array([0.02, -0.01, 0.0]))
        assert p.aim_var_m2 == pytest.approx((1 - gain) * prior)
        out[sd] = gain
        p.begin_trial(KNOW, np.random.default_rng(2), 1)
        np.testing.assert_allclose(p.policy.first_aim, np.asarray(KNOW.grasp_pos)
                                   + p.aim_correction)
    assert out[0.005] > 1.5 * out[0.03]


def test_nothing_learned_with_vision_or_without_a_lesson():
    p = person()
    p.begin_trial(KNOW, np.random.default_rng(1), 0, vision=True)
    p.policy.lesson = Lesson(np.array([0.02, 0.0, 0.0]), 0.01)
    p.end_trial()
    p.begin_trial(KNOW, np.random.default_rng(1), 1)
    p.end_trial()                                  # nothing carried to the set-down
    np.testing.assert_array_equal(p.aim_correction, np.zeros(3))


def test_proprioception_has_the_published_error_and_the_hand_does_not_jump():
    """The felt wrist is off by ~1 cm per trial (horizontal SD proprio_sd_m); the first action
    still holds the hand where it is."""
    errs = []
    for k in range(300):
        p = person()
        p.begin_trial(KNOW, np.random.default_rng(k), 0)
        a = step(p, 0.0, KNOW.home_pos)
        np.testing.assert_allclose(a.wrist_pos, KNOW.home_pos, atol=1e-12)
        errs.append(p.policy.felt_position(Proprioception(0.0, np.zeros(3), np.zeros(3), 0.0,
                                                      False))[:2])
    sd = np.std(np.asarray(errs), axis=0)
    assert np.all(np.abs(sd - p.params.policy.proprio_sd_m) < 0.002), sd


def test_hearing_the_object_fall_ends_the_search():
    """The cylinder's clatter on the floor (an event: its onset) tells the participant it is
    out of reach: they let go, lift the hand clear and search no more."""
    p = started()
    acts = run_quiet(p, 0.0, 50, KNOW.home_pos)
    assert p.policy.phase != Phase.DONE
    z0 = acts[-1].wrist_pos[2]
    acts = run_quiet(p, 0.5, 300, acts[-1].wrist_pos, fell=True)
    assert p.policy.phase == Phase.DONE
    assert [e for e in p.policy.events if e[1] == "heard it fall"]
    n_open = int(p.params.policy.open_time_s / 0.01)
    assert min(a.extensor for a in acts[: n_open - 1]) > 0
    assert max(a.flexor for a in acts) == 0.0
    assert all(a.extensor == 0.0 for a in acts[n_open + 2:])
    assert acts[-1].wrist_pos[2] > z0 + 0.07


def test_a_hand_heard_closing_by_itself_while_open_is_opened_again():
    """A reflex pulse answering a bump (or drift) heard during the reach is answered after the
    reaction time by an opening command for ``reopen_s``, and nothing else."""
    p = started()
    acts = run_quiet(p, 0.0, 150, KNOW.home_pos)
    assert p.policy.phase in (Phase.START, Phase.REACH) and max(a.extensor for a in acts) == 0
    burst = {i for k in range(3) for i in range(10 * k, 10 * k + 6)}
    heard, at = [], acts[-1].wrist_pos
    for i in range(100):
        speed = 0.3 if i in burst else (-0.1 if heard and heard[-1].extensor > 0 else 0.0)
        heard.append(step(p, 1.5 + 0.01 * i, at, speed))
        at = heard[-1].wrist_pos
    assert p.policy.phase != Phase.REZERO and p.policy.rezeros == 0
    opened = [i for i, a in enumerate(heard) if a.extensor > 0]
    assert opened, p.policy.events
    assert opened[0] * 0.01 == pytest.approx(p.params.perception.reaction_s, abs=0.02)
    assert len(opened) * 0.01 == pytest.approx(p.params.policy.reopen_s, abs=0.02)
    assert max(a.flexor for a in heard) == 0.0


def test_a_hand_that_keeps_closing_after_being_opened_is_re_zeroed():
    p = started()
    at = run_quiet(p, 0.0, 150, KNOW.home_pos)[-1].wrist_pos
    for i in range(300):                             # 3 s of creeping at 3 cm/s
        at = step(p, 1.5 + 0.01 * i, at, 0.03).wrist_pos
        if p.policy.phase == Phase.REZERO:
            break
    assert p.policy.phase == Phase.REZERO, p.policy.events
    assert 0.01 * i < 2.5


def test_a_first_twitch_early_in_the_trial_is_not_taken_for_drift():
    p = started()
    at = KNOW.home_pos
    for i in range(100):
        at = step(p, 0.01 * i, at, 0.3 if 50 <= i < 56 else 0.0).wrist_pos
    assert p.policy.rezeros == 0 and p.policy.phase != Phase.REZERO, p.policy.events
    assert [e for e in p.policy.events if e[1] == "twitch"]


def test_a_tactor_below_threshold_changes_nothing():
    """The same person and trial with no tactor drive and with a drive far below the detection
    threshold: the same actions (a silent cue shifts no other draw)."""
    def actions(amp):
        p = started()
        at, out = KNOW.home_pos, []
        for i in range(600):
            a = step(p, 0.01 * i, at, amp=amp)
            at = a.wrist_pos
            out.append((a.flexor, a.extensor, a.gaze_on_target, *a.wrist_pos))
        return np.array(out, float)
    np.testing.assert_array_equal(actions(0.0), actions(1e-6))


def test_perception_defaults_are_the_config_central_values():
    """``PerceptionParams``' defaults are the ``[participants]`` config's (central values of
    the drawn ones), and the population takes every shared key from the config."""
    from myotact.participants.perception import PerceptionParams
    from myotact.participants.population import _PERCEPTION_KEYS
    c = Config.default().participants
    d = PerceptionParams()
    assert d.threshold_db == c.threshold_db_mean
    assert d.jnd_intensity_db == 0.5 * (c.jnd_db_lo + c.jnd_db_hi)
    assert d.weber_frequency == pytest.approx(0.5 * (c.weber_freq_lo + c.weber_freq_hi))
    assert d.reaction_s == c.reaction_s_mean
    assert d.learn_r0 == pytest.approx(0.5 * (c.learn_r0_lo + c.learn_r0_hi))
    assert d.learn_rinf == c.learn_rinf
    assert d.learn_tau_trials == 0.5 * (c.learn_tau_lo + c.learn_tau_hi)
    assert (d.p_stall_detect, d.stall_delay_s) == (c.p_stall_detect, c.stall_delay_s)
    assert (d.wrist_force_threshold_n, d.wrist_force_noise_n) == (c.wrist_force_n,
                                                                  c.wrist_force_sd_n)
    for k in _PERCEPTION_KEYS:
        assert getattr(d, k) == getattr(c, k), k
    changed = {k: 0.9 * getattr(c, k) for k in _PERCEPTION_KEYS}   # within every range
    c2 = Config.default().replace(participants=changed)
    drawn = Population(c2).draw("P01", np.random.default_rng(0)).perception
    for k, v in changed.items():
        assert getattr(drawn, k) == v, k


def test_the_load_felt_while_carrying_is_evidence_of_the_hold():
    """While carrying, the felt lightening of the hand is a likelihood: none says held, the
    object's weight gone says dropped. The present load replaces the last (a level, not news
    to add up); not carrying, it says nothing."""
    pp = PolicyParams.from_config()
    w, sd = KNOW.object_weight_n, 0.75
    assert w == pytest.approx(0.1018 * 9.81)
    hb = HandBelief(pp, trust=0.0)
    p0 = hb.closure(0.043, 0)
    assert hb.carry_load(0.0, w, sd) > p0
    assert hb.carry_load(0.5 * w, w, sd) == pytest.approx(p0)
    once = hb.carry_load(w, w, sd)
    assert once < p0 and hb.carry_load(w, w, sd) == once
    hb.forget_load()
    assert hb.p_hold == pytest.approx(p0)
    assert hb.carry_load(w, w, 2 * sd) > hb.carry_load(w, w, sd)   # a coarser sense: less news
    # a clean drop seen through the load percept's filters (50 ms against 0.5 s) peaks at
    # ≈ 0.72 W: with the central push threshold (1.5 N, σ = load_sd_frac × it) the belief
    # hardly moves — the 1 N object's loss is seldom felt at the wrist; a fine load sense does
    sd_central = pp.load_sd_frac * 1.5
    hb.closure(0.043, 0)
    logit = lambda q: math.log(q / (1 - q))                             # noqa: E731
    assert abs(logit(hb.carry_load(0.72 * w, w, sd_central)) - logit(p0)) < 0.15
    assert hb.carry_load(0.72 * w, w, 0.3) < 0.35


def test_the_finger_speed_is_heard_with_noise_and_a_silent_motor_silent():
    """The monitors and the heard travel use the speed as heard: the closure's gain (CV
    travel_noise) times a per-period noise (CV heard_speed_cv); 0 is heard as 0."""
    p = started()
    at = KNOW.home_pos
    heard = []
    for i in range(200):
        at = step(p, 0.01 * i, at, 0.0 if i < 100 else 0.01).wrist_pos
        heard.append(p.policy.heard_speed_m_s)
    assert heard[:100] == [0.0] * 100
    # the heard travel is the sum of the heard speed (not of the true one)
    assert p.policy.heard_travel_m == pytest.approx(sum(heard) * 0.01, rel=1e-12)
    assert p.policy.heard_travel_m != pytest.approx(1.0 * 0.01, rel=1e-3)
    h = np.array(heard[100:]) / 0.01
    cv = p.params.policy.heard_speed_cv
    assert np.std(h) / np.mean(h) == pytest.approx(cv, rel=0.3)
    exact = started(heard_speed_cv=0.0, travel_noise=0.0)
    step(exact, 0.0, KNOW.home_pos, 0.0123)
    assert exact.policy.heard_speed_m_s == 0.0123


@pytest.mark.parametrize("gap_m", [0.025, 0.039, 0.045, 0.05])
def test_the_taps_locate_the_object_and_the_hand_closes_where_they_put_it(gap_m):
    """Each tap moves the open hand sideways until a push is felt at the wrist; where the hand
    was when it touched (the felt position less the movement during the percept's delay) says
    where the object is, and the hand closes where a good grasp would be: moved by
    ``tap_hold_m`` − the mean touch distance (back when the object was met early, on when late,
    not at all when as from the good pose). The world: an object ``gap_m`` from the taps'
    start, pushing back as a stiff spring (4 N/mm)."""
    p = started(proprio_sd_m=0.0, motor_endpoint_cv=0.0, explore_taps=3, tap_distance_cv=0.0)
    pp = p.params.policy

    def spring(at, home, out):
        return -4000.0 * max(0.0, float(np.dot(at - home, out)) - gap_m) * out

    closing_at, home, out = _explore(p, spring)
    centre = [e for e in p.policy.events if e[1] == "centre"]
    moved = float(np.dot(closing_at - home, out))
    if gap_m > pp.travel_hold_m + pp.tap_push_m:              # beyond the finger reach
        assert not centre and moved == pytest.approx(0.0, abs=1e-3)
        return
    assert centre, p.policy.events
    assert moved == pytest.approx(gap_m - pp.tap_hold_m, abs=0.004), centre


def _explore(p, obstacle, n=6000, until=Phase.CLOSE, close_travel_m=None, homes=None):
    """Run a person's exploration against ``obstacle(at, home, out) → wrist force`` (the first
    tap's home and direction as the test sees them); returns (wrist where ``until`` began,
    home, out). With ``close_travel_m``, a closure is heard travelling that far, then stalls;
    ``homes`` collects where each PROBE began; ``until``: a phase, or a test of ``homes``."""
    at, home, out, travel, last = np.asarray(KNOW.home_pos, float), None, None, 0.0, None
    opening = False
    for i in range(n):
        t = 0.01 * i
        ph = p.policy.phase
        if ph == Phase.PROBE and last != Phase.PROBE and homes is not None:
            homes.append(at.copy())
        last = ph
        if ph == Phase.PROBE and home is None:
            home = at.copy()
        if home is not None and out is None and np.linalg.norm(at - home) > 0.002:
            out = (at - home) / np.linalg.norm(at - home)     # the taps' direction
        if (ph == until) if isinstance(until, Phase) else until(homes):
            return at, home, out
        v, stalled = 0.0, False
        if ph == Phase.CLOSE and close_travel_m is not None:
            v = 0.1 if travel < close_travel_m else 0.0
            travel += v * 0.01
            stalled = v == 0.0
        elif opening and travel > 0.0:                  # the hand opens as it is told
            v = -0.1
            travel = max(0.0, travel - 0.001)
        force = obstacle(at, home, out) if out is not None else np.zeros(3)
        a = p.act(Proprioception(t, at, force, v, stalled), 0.0, 250.0, 0.0, 0.0)
        at = np.asarray(a.wrist_pos, float)
        opening = a.extensor > 0.0
    raise AssertionError(f"{until.name} never began: {p.policy.events}")


def _object_at(near, far):
    """An object whose near face is ``near`` (m) from the first taps' home along the taps'
    direction (negative: toward the fingers' side) and that is ``far`` − ``near`` thick, as
    deep as the home ± 2 cm: it pushes back on the hand's part that enters it as a stiff
    spring (4 N/mm); a hand approaching from behind at another lateral place passes it."""
    def obstacle(at, home, out):
        d = float(np.dot(at - home, out))
        depth = float(np.dot(at - home, np.asarray(KNOW.approach_dir, float)))
        lo, hi = sorted((near, far))
        if abs(depth) > 0.02 or not lo < d < hi:
            return np.zeros(3)
        return -4000.0 * (d - near) * out
    return obstacle


def _beyond_fingers(gap):
    # the back of the fingers meets it after the hand moved ``gap`` against the taps
    return _object_at(-gap, -gap - KNOW.object_diameter_m)


def test_a_sweep_finds_what_the_taps_did_not_and_the_hand_closes_there():
    """Taps toward the thumb's side that meet nothing, then a sweep toward the fingers' side
    (``sweep_m``): the thumb's pad meets an object 2 cm that way; the likelier reading (the
    object between fingers and thumb, 2 cm nearer the fingers than a good grasp has it) moves
    the hand 2 cm that way before it closes. With ``sweep_m`` = 0 there is no sweep: the hand
    closes where the taps began."""
    gap = 0.02
    for sweep_m, expect in ((0.05, gap), (0.0, 0.0)):
        p = started(proprio_sd_m=0.0, motor_endpoint_cv=0.0, explore_taps=2,
                    tap_distance_cv=0.0, sweep_m=sweep_m)
        closing_at, home, out = _explore(p, _beyond_fingers(gap))
        swept = [e for e in p.policy.events if e[1] == "sweep"]
        assert bool(swept) == (sweep_m > 0), p.policy.events
        assert float(np.dot(home - closing_at, out)) == pytest.approx(expect, abs=0.004)


def test_after_nothing_between_a_sweep_reads_a_touch_as_beyond_the_fingers():
    """A person who trusts the tactor and whose first tap met nothing believes nothing lies
    between fingers and thumb; the sweep toward the fingers' side touches 2 cm out. Unsure
    where the object is (a wide aim prior), they read it as the back of the fingers on an object
    beyond them and, rather than slide the hand through it, back off and approach it anew:
    the next taps begin that far over (2 cm + the object's diameter + ``tap_hold_m`` +
    ``finger_width_m``)."""
    gap = 0.02
    par = Population().draw("T01", np.random.default_rng(0))
    pol = dataclasses.replace(par.policy, proprio_sd_m=0.0, motor_endpoint_cv=0.0,
                              explore_taps=2, tap_distance_cv=0.0, sweep_m=0.05,
                              aim_prior_sd_m=0.2)
    p = Participant(dataclasses.replace(par, policy=pol))
    p.learn_calibration({"lower_flexor": 0.01, "upper_flexor": 0.1, "lower_extensor": 0.01,
                         "upper_extensor": 0.1})
    p.cue_experience = [60, 0]                       # every held closure vibrated
    p.begin_trial(KNOW, np.random.default_rng(1), 0)
    homes = []
    _explore(p, _beyond_fingers(gap), until=lambda h: len(h) >= 2, homes=homes)
    kinds = [e[1] for e in p.policy.events]
    assert "nothing between" in [e[2] for e in p.policy.events if e[1] == "tap"], kinds
    assert "sweep" in kinds and "outside" in kinds, p.policy.events
    first, second = homes[0], homes[1]
    lateral = np.asarray(KNOW.finger_dir, float)     # from the thumb toward the fingers
    width = gap + KNOW.object_diameter_m + pol.tap_hold_m + pol.finger_width_m
    assert float(np.dot(second - first, lateral)) == pytest.approx(width, abs=0.006)


@pytest.mark.parametrize("early", [0.008, 0.015])
def test_an_empty_closure_where_the_likelier_reading_put_it_tries_the_other(early):
    """A touch early in a tap is the fingers meeting an object near them, or the thumb's back
    meeting one beyond the thumb. A person unsure where the object is (a wide aim prior) takes
    the likelier and, when the hand closes there on nothing, tries the other next: the next
    taps begin beyond the thumb, ``early`` + ``thumb_width_m`` + the object's diameter past
    the first taps' home."""

    pp0 = PolicyParams.from_config()
    thumb_side = _object_at(early, early + pp0.thumb_width_m + 0.5 * KNOW.object_diameter_m)
    p = started(proprio_sd_m=0.0, motor_endpoint_cv=0.0, explore_taps=2, tap_distance_cv=0.0,
                aim_prior_sd_m=0.2, travel_noise=0.01, heard_speed_cv=0.0)
    homes = []
    _, home, out = _explore(p, thumb_side, until=lambda h: len(h) >= 2, close_travel_m=0.061,
                            homes=homes, n=3000)
    verdicts = [e[2] for e in p.policy.events if e[1] == "verdict"]
    other = [e for e in p.policy.events if e[1] == "other reading"]
    assert verdicts and verdicts[-1] == "empty" and other, p.policy.events
    pp = p.params.policy
    width = pp.tap_hold_m + pp.thumb_width_m + KNOW.object_diameter_m
    assert float(other[0][2].split()[0]) / 100 == pytest.approx(-width, abs=1e-3)
    assert len(homes) >= 2, p.policy.events
    beyond = early + pp.thumb_width_m + KNOW.object_diameter_m
    assert float(np.dot(homes[1] - homes[0], out)) == pytest.approx(beyond, abs=0.003)
