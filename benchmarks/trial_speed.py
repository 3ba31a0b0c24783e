"""Per-tick wall and CPU time of closed-loop trials of one simulated participant.

    PYTHONPATH=src python benchmarks/trial_speed.py [--trials 4] [--seconds 60]

Participant P01 of seed 0 (calibrated), the compiled controller in the tactile condition, the
compiled bench and trial loop; one 2 s warm-up trial, then ``--trials`` trials of ``--seconds``
(trial seeds 0, 1, …). Prints µs per tick, wall and CPU. To compare two versions of the code on
a machine whose speed drifts, run both at once, one per core (each is single-threaded), e.g.
``(cd A && python benchmarks/trial_speed.py) & (cd B && python benchmarks/trial_speed.py)``.
"""
import argparse
import time

import numpy as np

from myotact.bench import Bench
from myotact.config import Config
from myotact.control.fast import FastController
from myotact.participants import draw_cohort
from myotact.study.trial import calibrate_participant, run_trial

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--trials", type=int, default=4)
ap.add_argument("--seconds", type=float, default=60.0)
a = ap.parse_args()

cfg = Config.default()
p = draw_cohort(2, 0, cfg)[0]
cal = calibrate_participant(p, cfg)
c2 = cfg.replace(calibration=cal.as_config_section())
bench = Bench(c2, seed=0)
ctrl = FastController(c2, "tactile")
run_trial(p, bench, ctrl, limit_s=2.0, rng=np.random.default_rng(99))
t0, c0, n = time.perf_counter(), time.process_time(), 0
for i in range(a.trials):
    n += run_trial(p, bench, ctrl, limit_s=a.seconds, rng=np.random.default_rng(i),
                   trial_index=i).steps
w, c = time.perf_counter() - t0, time.process_time() - c0
print(f"{n} ticks: {w / n * 1e6:.2f} µs per tick wall, {c / n * 1e6:.2f} CPU")
