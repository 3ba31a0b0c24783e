"""The closed loop of one trial on the real bench and controller (myotact.study.trial)."""
import ast
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from myotact.bench import Bench
from myotact.config import Condition, Config
from myotact.control import Controller
from myotact.participants import Participant, Population
from myotact.participants.policy import Phase
from myotact.study.trial import RECORDED_SIGNALS, calibrate_participant, run_trial

#: a participant who remembers the layout exactly and feels the own wrist exactly (no reach,
#: orientation, placement, proprioceptive or endpoint error)
SKILLED = dict(bias_along_m=0.0, bias_lateral_m=0.0, sd_along_frac=0.0, sd_lateral_deg=0.0,
               sd_height_m=0.0, sd_yaw_deg=0.0, place_sd_m=0.0, proprio_sd_m=0.0,
               motor_endpoint_cv=0.0)


def make(seed=0, **policy):
    """A person drawn from the population (the same whatever the condition they take part
    in), with ``policy`` fields replaced."""
    par = Population().draw("T01", np.random.default_rng(seed))
    return Participant(dataclasses.replace(par, policy=dataclasses.replace(par.policy, **policy)))


def run(p, condition="standard", seed=0, limit_s=30.0, rng_seed=1, drift_floor=None, rezero=False):
    """One trial after calibration; ``drift_floor`` (flexor, extensor; fraction of MVC): the
    electrode drift floor set after the calibration; ``rezero``: the participant re-zeroed at
    rest (with that drift) before the trial."""
    from myotact.control import EnvelopeFilter
    cfg = Config.default()
    cal = calibrate_participant(p, cfg)
    cfg = cfg.replace(calibration=cal.as_config_section())
    if drift_floor is not None:
        p.emg.drift_floor[:] = drift_floor
    bench = Bench(cfg, seed=seed)
    ctrl = Controller(cfg, condition)
    if rezero:
        ctrl.rezero(EnvelopeFilter(cfg).process(p.rest_window(2.0))[1000:])
    return run_trial(p, bench, ctrl, limit_s=limit_s, rng=np.random.default_rng(rng_seed))


@pytest.mark.slow
def test_same_seed_same_trial_and_every_signal_recorded():
    a = run(make(3), "tactile", seed=3, limit_s=6.0)
    b = run(make(3), "tactile", seed=3, limit_s=6.0)
    assert a.steps == b.steps == 6000
    assert set(RECORDED_SIGNALS) <= set(a.signals)
    for name in RECORDED_SIGNALS:
        assert a.signals[name].shape[0] == a.t.size
        np.testing.assert_array_equal(a.signals[name], b.signals[name], err_msg=name)
    c = run(make(3), "tactile", seed=3, limit_s=6.0, rng_seed=2)
    assert not np.array_equal(a.signals["emg_flexor"], c.signals["emg_flexor"]) or \
        not np.array_equal(a.signals["gaze_on_target"], c.signals["gaze_on_target"])


@pytest.mark.slow
def test_skilled_participant_completes_a_tactile_trial():
    def practised(s):
        p = make(s, **SKILLED)
        p.cue_experience = [6, 0]        # practice taught that a held object vibrates
        return p
    results = [run(practised(s), "tactile", seed=s, limit_s=60.0) for s in (2, 0)]
    done = [r for r in results if r.success]
    assert done, [(r.score, r.attempts) for r in results]
    r = done[0]
    assert r.score == 1.0 and r.time_remaining > 0
    assert r.duration_s == pytest.approx(r.steps / 1000)
    # the trial ended on the scorer's success: the object rests in the end bin
    assert r.signals["object_pos"][-1][0] > 0.05


@pytest.mark.slow
def test_feedback_switched_off_explores_longer_on_the_same_seeds():
    """A participant whose reach undershoots by 4 cm (1.3 SD of the population's constant
    error): the same person, the same seeds, with and without the tactor. With it, a touch on
    the fingertips says "deeper" and an empty hand is felt at once, so the exploration ends
    sooner in a grasp that lifts the object; without it the search is blind. Exploration time
    = time until the object is first lifted out of the start bin (the limit if never)."""
    limit = 40.0
    explore = {"tactile": 0.0, "standard": 0.0}
    score = {"tactile": 0.0, "standard": 0.0}
    for s in range(4):
        for cond in explore:
            p = make(s, **dict(SKILLED, bias_along_m=-0.04))
            # what practice in the condition taught: grasps that held vibrated, or were silent
            p.cue_experience = [6, 0] if cond == "tactile" else [0, 6]
            r = run(p, cond, seed=s, limit_s=limit)
            lift = r.milestone_times_s[0]
            explore[cond] += lift if np.isfinite(lift) else limit
            score[cond] += r.score
    assert explore["standard"] > explore["tactile"], (explore, score)
    assert score["tactile"] > score["standard"], (explore, score)


@pytest.mark.slow
def test_reflexes_change_outcomes_where_needed():
    """Over-grasp: a participant who squeezes at full command for 2 s after the stall, and a
    light grip with a fast transport; the same participant and seeds with the reflexes on
    (no feedback) and off. With the reflexes the thumb pad is loaded less (eq. 4).
    (Sessions 1–4 also asserted fewer slip detections with the reflexes; since the fabric's lag
    (session 5) these scenarios give 0–1 detections in all, too few to compare: the "light" grip
    still reaches 4.7 V, so nothing slides. The slip reflex's outcome is tested with jerks
    after a light grasp, below.)"""
    reflex_only = Condition("reflex-only", feedback=False, reflexes=True)
    # without the exploration's taps: with them the fingers and the thumb pad bump the object
    # before the grasp and the slip reflex answers some bumps with pulses (counted as slips)
    NO_TAPS = dict(SKILLED, explore_taps=0)
    loaded = 0
    drop = []
    slips = {"reflex": 0, "none": 0}
    for s in range(3):
        for pol, limit in ((dict(NO_TAPS, close_s=1.0, close_hold_s=2.0), 12.0),
                           (dict(NO_TAPS, close_s=0.35, close_hold_s=0.0,
                                 transport_speed_m_s=0.3), 20.0)):
            with_r = run(make(s, **pol), condition=reflex_only, seed=s, limit_s=limit)
            without = run(make(s, **pol), condition="standard", seed=s,
                          limit_s=limit)
            slips["reflex"] += with_r.fast_slips + with_r.slow_slips
            slips["none"] += without.fast_slips + without.slow_slips
            if without.signals["pressure"].max() > 1.0:      # the pad was loaded
                loaded += 1
                drop.append(without.signals["pressure"].max() - with_r.signals["pressure"].max())
    assert loaded >= 2
    # lower in every loaded case, by more than 0.1 V on average (measured in session 4: 0.09 to
    # 1.75 V; the smallest where the run without reflexes first closed on the bin's walls, felt
    # the lift held fast and grasped again)
    assert min(drop) > 0.0 and np.mean(drop) > 0.1, drop
    assert slips["reflex"] <= slips["none"], slips


def _jerked(condition: str, seed: int = 1) -> tuple[float, int]:
    """A 5 N grasp (scripted), lifted 10 cm; then the Controller holds the motor with no
    voluntary command while the wrist is jerked 8 cm down and up three times (60 ms each way).
    Returns the object's final height above its start and the fast slips detected."""
    from myotact.bench import scripted
    from myotact.signals import SensorFrame
    cfg = Config.default()
    bench = Bench(cfg, seed=seed)
    g = bench.geometry
    z0 = float(bench.truth().object_pos[2])
    top = scripted.grasp_to_force_and_lift(bench, 5.0, lift_m=0.10)
    ctrl = Controller(cfg.replace(emg={"envelope": False}), condition)
    fast = 0
    for k, pos in enumerate(scripted.shake_path(top, drop_m=0.08, drop_s=0.06)):
        pv, cv = bench.sensor_volts()
        cmd = ctrl.step(SensorFrame(k * 0.001, 0.0, 0.0, pv, cv))
        fast += cmd.fast_slip
        bench.set_motor(cmd.motor)
        bench.set_wrist_target(pos, g.hand_quat)
        bench.step()
    return float(bench.truth().object_pos[2]) - z0, fast


def test_the_slip_reflex_keeps_a_jerked_object():
    """The load changes the anti-slip reflex exists for (paper §II-B-3): the grasp reads 1.7 V
    (above p_g) after the lift; the jerks make it slide. Without the reflex the slips are only
    detected and the object falls back into the bin; with it the first fast slip's 60 ms
    closing pulse re-grips and the object is still held 10 cm up
    (``benchmarks/reflex_on_bench.py`` prints the same for 50, 60 and 80 ms jerks)."""
    held_std, fast_std = _jerked("standard")
    held_tac, fast_tac = _jerked("tactile")
    assert fast_std >= 1 and fast_tac >= 1          # detected in both conditions
    # dropped: it fell back (the flat-ended cylinder may come to lie across the bin's rim,
    # 2–3 cm above its start; a held one is ≥ 8 cm up)
    assert held_std < 0.05
    assert held_tac > 0.08                         # still held, lifted


def test_participants_sees_only_what_a_person_senses():
    """The participants package imports nothing that could read the simulator."""
    root = Path(__file__).resolve().parents[2] / "src" / "myotact" / "participants"
    allowed = {"myotact.signals", "myotact.config", "myotact.participants"}
    for f in root.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for n in names:
                top = n.split(".")[0]
                assert top in {"numpy", "scipy", "numba", "math", "dataclasses", "collections",
                               "enum", "__future__", "myotact", "typing"}, (f.name, n)
                if top == "myotact":
                    assert any(n == a or n.startswith(a + ".") for a in allowed), (f.name, n)


def test_bad_arguments():
    p = make(0)
    cfg = Config.default()
    bench = Bench(cfg, seed=0)
    ctrl = Controller(cfg, "standard")
    with pytest.raises(ValueError, match="limit_s"):
        run_trial(p, bench, ctrl, limit_s=-1.0, rng=np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        run_trial(p, bench, ctrl, limit_s=1.0, rng=0)


@pytest.mark.slow
def test_a_hand_closed_by_drift_is_noticed_and_re_zeroed():
    """Flexor drift large enough to close the hand at rest (the envelope floor raised to
    60 % of MVC after calibration): the participant hears the hand close by itself, or finds
    that it does not open, goes to re-zero, and the hand obeys again (a session-3 finding: a
    hand stuck closed was never re-zeroed, and the participant failed every later trial)."""
    r = run(make(0, **SKILLED), "tactile", limit_s=20.0, drift_floor=[0.6, 0.0])
    assert r.rezeros >= 1, r.extra["events"][:10]
    t_detect = next(t for t, ev, _ in r.extra["events"] if ev == "re-zero")
    t_back = next(t for t, ph in r.extra["phases"] if t > t_detect and ph != Phase.REZERO)
    s_f = r.signals["s_flexor"]
    before = (r.t > 0.5) & (r.t < t_back)
    # heard at once, opened harder (full effort after 1.1 s of opening), then re-zeroed after
    # 0.6 s at full effort (session 5; before the harder opening: < 2 s)
    assert t_detect < 2.5
    assert np.median(s_f[before]) > 0.5              # the drift held the flexor channel on
    # after the re-zero: the flexor channel is quiet at rest again and the hand opens
    after = (r.t > t_back) & (r.t < t_back + 2.0)
    assert np.percentile(s_f[after], 75) < 0.05
    assert r.signals["aperture"][after].max() > 0.08


@pytest.mark.slow
def test_a_hand_held_open_by_drift_is_noticed_and_re_zeroed():
    """The extensor's drift outweighing the flexor: closing gives no command at all (the motor
    stays silent), which the participant notices and re-zeroes; then the hand closes."""
    r = run(make(0, **SKILLED, explore_taps=0), limit_s=30.0, drift_floor=[0.0, 0.8])
    events = r.extra["events"]
    assert r.rezeros >= 1, events[:10]
    t_detect, _, why = next(e for e in events if e[1] == "re-zero")
    assert "does not close" in why
    t_back = next(t for t, ph in r.extra["phases"] if t > t_detect and ph != Phase.REZERO)
    after = r.t > t_back
    assert np.percentile(r.signals["s_extensor"][after], 50) < 0.05
    assert r.signals["aperture"][after].min() < 0.04     # it closes again


@pytest.mark.slow
def test_a_grasp_on_the_bin_is_felt_held_fast_and_made_again_higher():
    """A participant who remembers the object 1.5 cm too low closes the hand on the start bin's
    walls; the lift is held fast (the arm feels the bin, not a 100 g object), so they let go
    and grasp again higher, and the object comes out of the bin. Before this rule (session 4)
    the same participant pulled on the bin with up to 80 N, 'felt the drop' when the fingers
    slid off, and grasped the bin again at the same height for the whole trial (score 0).
    Since issue 15 the flat-ended cylinder, tilted 3–5° against the bin's wall by the first
    grasp, can jam on the next one too (held fast again): it comes out at the third, higher
    still, after ≈ 22 s, hence the 30 s limit (was 20 s)."""
    p = make(0, **SKILLED, explore_taps=0)      # (the taps would only delay the grasps)
    p.aim_correction = np.array([0.0, 0.0, -0.015])
    r = run(p, limit_s=30.0)
    events = r.extra["events"]
    t_stuck = next((t for t, ev, _ in events if ev == "stuck"), None)
    assert t_stuck is not None, events[:8]
    grasps = r.extra["grasps"]
    first = next(g for g in grasps if g[0] < t_stuck)
    later = [g for g in grasps if g[0] > t_stuck]
    assert later, events
    assert later[0][2][2] > first[2][2] + 0.01          # grasped again, at least 1 cm higher
    opened = r.t[(r.t > t_stuck) & (r.signals["u_open"] > 0)]
    assert opened.size and opened[0] - t_stuck < 0.5    # let go at once
    assert r.score >= 1 / 3                              # and lifted it out of the start bin


@pytest.mark.slow
@pytest.mark.parametrize("floor", [0.3, 0.5])
def test_a_hand_sluggish_after_a_re_zero_is_squeezed_harder(floor):
    """After a re-zero the offset subtracts the drift floor's mean envelope, but a contraction
    and the floor add in quadrature, so the practised effort now gives S_f ≈ 0: the hand does not
    close. The participant squeezes harder, up to a maximal contraction, and the hand closes on
    the object. With the effort held at the practised level (the rise never ending) it stays
    open (session 3: seed 3's P01 scored 0 in 15 of its last 16 trials this way)."""
    def sluggish(**more):
        return run(make(0, **SKILLED, explore_taps=1, **more), limit_s=12.0,
                   drift_floor=[floor, 0.0], rezero=True)
    r = sluggish()
    assert r.signals["aperture"].min() < 0.04, r.extra["events"][:6]
    r = sluggish(effort_rise_s=1e9)
    assert r.signals["aperture"].min() > 0.08, r.extra["events"][:6]


@pytest.mark.slow
def test_finger_taps_touch_the_object_with_the_strip_before_the_grasp():
    """Exploration is physical: after the approach, each lateral tap brings the fingers'
    palmar face (the contact-location strip) onto the object, so the strip counts contact
    onsets before the grasp (the paper's exploration contacts), in PROBE; the thumb pad is not
    what the taps touch."""
    from myotact.study.metrics import contact_onsets, grasp_index
    cfg = Config.default()
    r = run(make(0, **SKILLED, explore_taps=5), "standard", seed=0, limit_s=20.0)
    s = r.signals
    k_grasp = grasp_index(s["pressure"], cfg.reflex.p_grasp_v, hold_ticks=1000) or r.steps
    onsets = contact_onsets(s["contact_side"], debounce_ticks=20)
    before = onsets[onsets < k_grasp]
    phases = np.zeros(r.steps, dtype=int)
    for t, ph in r.extra["phases"]:
        phases[int(round(t * 1000)):] = ph
    probe = phases == Phase.PROBE
    assert int(np.sum(probe[before])) >= 3, (len(before), r.extra["events"])
    # in PROBE the thumb pad stays below the grasp threshold (the taps touch with the fingers)
    assert float(np.max(s["pressure"][probe])) < cfg.reflex.p_grasp_v
