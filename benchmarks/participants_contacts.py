"""Where the exploration contacts come from: per trial, the strip's contact onsets before the
grasp by phase and side, the thumb pad's touches, the participant's decisions, where the object
stood at each set-down and where it sat in the hand at each grasp verdict.

    PYTHONPATH=src python benchmarks/participants_contacts.py [--seed 0] [--index 0] [--trials 2]

The cohort, calibration and seeds are those of ``participants_trial.py``. A *thumb touch* is an
onset of ``pressure >= [reflex] p_grasp_v`` (the thumb pad) with no strip contact at the time.
"""
import argparse
from collections import Counter

import numpy as np

from myotact.bench import Bench
from myotact.config import Config
from myotact.control import Controller
from myotact.participants import Phase, draw_cohort
from myotact.study.metrics import contact_onsets, grasp_index, trial_metrics
from myotact.study.runner import assign_conditions
from myotact.study.trial import calibrate_participant, run_trial

ap = argparse.ArgumentParser()
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--index", type=int, default=0)
ap.add_argument("--trials", type=int, default=2)
a = ap.parse_args()

cfg = Config.default()
p = draw_cohort(16, a.seed, cfg)[a.index]
p.condition = assign_conditions(16, a.seed, ("standard", "tactile"))[a.index]
cal = calibrate_participant(p, cfg)
cfg2 = cfg.replace(calibration=cal.as_config_section())
bench = Bench(cfg2, seed=a.seed)
ctrl = Controller(cfg2, p.condition)
for i in range(a.trials):
    r = run_trial(p, bench, ctrl, limit_s=60.0, rng=np.random.default_rng(a.seed * 1000 + i))
    s = r.signals
    n = len(s["pressure"])
    ph = np.zeros(n, dtype=int)
    for t, k in r.extra["phases"]:
        ph[int(t * 1000):] = k
    side = np.asarray(s["contact_side"])
    kg = grasp_index(s["pressure"], cfg.reflex.p_grasp_v, hold_ticks=1000)
    kg = n if kg is None else kg
    on = contact_onsets(side, debounce_ticks=round(cfg.study.contact_debounce_s / 0.001))
    on = on[on < kg]
    by = Counter((Phase(ph[k]).name, int(side[k])) for k in on)
    thumb = np.asarray(s["pressure"]) >= cfg.reflex.p_grasp_v
    t_on = np.flatnonzero(thumb[1:kg] & ~thumb[:kg - 1]) + 1
    t_alone = [k for k in t_on if side[k] == 0]
    ev = Counter(e for _, e, _ in r.extra.get("events", []))
    m = trial_metrics({"score": r.score, "time_remaining": r.time_remaining,
                       "completed": r.success, "duration_s": r.steps / 1000.0}, {**s, "t": np.arange(n) / 1000.0}, cfg)
    print(f"{p.id} {p.condition} trial {i}: score {r.score:.2f} t_rem {r.time_remaining:.1f} "
          f"grasp at {kg / 1000:.1f} s, strip onsets before it {len(on)} "
          f"(expl {m['exploration_rate']:.3f}/s, fast {m['fast_slip_rate']:.3f}/s); "
          f"thumb touches {len(t_on)} ({len(t_alone)} without the strip)")
    print("   onsets by (phase, side 1 palmar 2 dorsal):", dict(by))
    print("   phase time before the grasp (s):",
          {Phase(k).name: round(float(np.sum(ph[:kg] == k)) / 1000, 1) for k in np.unique(ph[:kg])})
    print("   decisions:", dict(ev))
    # the set-downs: where the object was (relative to the end bin's centre, world x = the
    # hand's thumb→finger axis, world y = along the approach and the fingers) when it stopped
    c = np.asarray(bench.geometry.end_bin_centre, float)
    for t, e, d in r.extra.get("events", []):
        if e in ("on the rim", "set down"):
            k = min(int(t * 1000), n - 1)
            o = s["object_pos"][k] - c
            print(f"   {t:5.1f} s {e} ({d}): object at dx {o[0] * 100:+.1f} dy {o[1] * 100:+.1f}"
                  f" cm, {o[2] * 100:.1f} cm up")
    # each grasp verdict: where the object sat in the hand (object − wrist, less the good
    # grasp's), cm, and the belief that it is held
    nominal = np.asarray(bench.geometry.object_start_pos) - np.asarray(bench.geometry.grasp_pos)
    for t, v, w, x, p_held in r.extra.get("grasps", []):
        k = min(int(t * 1000), n - 1)
        off = (s["object_pos"][k] - w - nominal) * 100
        print(f"   {t:5.1f} s grasp {v} (p held {p_held:.2f}): object in the hand off the good grasp "
              f"by {np.round(off, 1)} cm")
