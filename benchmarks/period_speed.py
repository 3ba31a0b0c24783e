"""The fused policy period against the three calls it replaced, and both against bare physics,
measured in one run on the same trials.

    PYTHONPATH=src python benchmarks/period_speed.py [--trials 4] [--seconds 60]

Participant P01 of seed 0 (calibrated), the compiled controller in the tactile condition and the
compiled bench. Each trial is run twice from the same participant state (a deep copy) on two
benches of the same seed: once with the fused period (``fastloop.sense`` and
``fastloop.run_period``: two compiled calls per period) and once through the three calls per
period of before (``bench.set_wrist_target``, ``participant.emg_block``, ``CompiledTicks.run``,
taken when ``emg_block`` is overridden); the order alternates trial by trial, and the two trials
must be identical (steps, score, every signal). Then bare ``mujoco.mj_step`` of the same model
for as many steps. Prints µs per tick of each, the speed-up (three calls ÷ fused) and bare ÷
fused (simulated seconds per wall second of the closed loop over those of bare physics).
"""
import argparse
import copy
import time

import mujoco
import numpy as np

from myotact.bench import Bench
from myotact.config import Config
from myotact.control.fast import FastController
from myotact.participants import Participant, draw_cohort
from myotact.study.trial import calibrate_participant, run_trial


class ThreeCalls(Participant):
    """The same participant; overriding ``emg_block`` makes ``run_trial`` take the three
    calls per period."""

    def emg_block(self, n):
        return super().emg_block(n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=60.0)
    a = ap.parse_args()

    cfg = Config.default()
    p = draw_cohort(2, 0, cfg)[0]
    cal = calibrate_participant(p, cfg)
    c2 = cfg.replace(calibration=cal.as_config_section())
    paths = {"fused": (Bench(c2, seed=0), FastController(c2, "tactile")),
             "three calls": (Bench(c2, seed=0), FastController(c2, "tactile"))}
    for bench, ctrl in paths.values():                 # warm-up (and numba's cache load)
        run_trial(copy.deepcopy(p), bench, ctrl, limit_s=2.0, rng=np.random.default_rng(99))
    wall = dict.fromkeys(paths, 0.0)
    cpu = dict.fromkeys(paths, 0.0)
    steps = 0
    for i in range(a.trials):
        order = list(paths) if i % 2 == 0 else list(paths)[::-1]
        res, person = {}, {}
        for name in order:
            q = person[name] = copy.deepcopy(p)
            q.__class__ = ThreeCalls if name == "three calls" else Participant
            bench, ctrl = paths[name]
            t0, c0 = time.perf_counter(), time.process_time()
            res[name] = run_trial(q, bench, ctrl, limit_s=a.seconds, trial_index=i,
                                  rng=np.random.default_rng(i))
            wall[name] += time.perf_counter() - t0
            cpu[name] += time.process_time() - c0
        r, s = res["fused"], res["three calls"]
        if (r.steps, r.score) != (s.steps, s.score) or any(
                not np.array_equal(r.signals[k], s.signals[k], equal_nan=True)
                for k in r.signals):
            raise SystemExit(f"trial {i}: the two paths differ")
        steps += r.steps
        p = person["fused"]                             # the next trial from the state after
    bench = paths["fused"][0]
    bench.reset()
    m, d = bench.model, bench.data
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    bare = time.perf_counter() - t0
    for name in paths:
        print(f"{name:12s} {wall[name] / steps * 1e6:6.2f} µs per tick wall, "
              f"{cpu[name] / steps * 1e6:6.2f} CPU")
    print(f"{'bare mj_step':12s} {bare / steps * 1e6:6.2f} µs per step ({steps} steps, "
          f"{a.trials} trials, identical on both paths)")
    print(f"speed-up of the fused period: {wall['three calls'] / wall['fused']:.3f} wall, "
          f"{cpu['three calls'] / cpu['fused']:.3f} CPU; bare / fused: "
          f"{bare / wall['fused']:.3f}, bare / three calls: {bare / wall['three calls']:.3f}")


if __name__ == "__main__":
    main()
