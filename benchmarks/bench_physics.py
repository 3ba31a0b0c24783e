"""Bench speed: bare MuJoCo stepping of the scene vs the closed loop with sensors and controller.

    python benchmarks/bench_physics.py [--repeats 5] [--condition tactile]

One scripted pick-and-place trial (reach, close by sEMG, lift, carry 17.5 cm, set down, open,
withdraw; about 8 s simulated) runs as a closed loop, per 1 ms tick:

    bench.set_wrist_target(...)          # the participant's arm (a precomputed path), every
                                         # --period ticks (10: the policy period of a study)
    frame = device.read()                # sEMG sample + sensor volts (divider, strip, noise, ADC)
    command = controller.step(frame)     # the compiled tick (control.fast.FastController,
                                         # what the simulated study runs) or the reference
                                         # myotact.control.Controller: both timed
    device.write(command)                # motor command, mj_step

The bench's own per-tick path (sensor volts, motor rules, the arm's force limit) runs compiled
(``Bench(compiled=True)``, the default) or as its Python reference (``compiled=False``); five
closed loops are timed: ``device.tick(controller)`` (read → step → write as one compiled call),
everything compiled in three calls, the reference controller, the reference bench, both
references; and a sixth, the simulated study's: :class:`myotact.study.fastloop.CompiledTicks`,
which runs the ticks between two wrist targets as one compiled call (sensor volts, controller,
motor, MuJoCo's ``mj_step``, the recording of every signal and the trial's scorer).

The wrist targets and motor commands of that run are recorded and replayed as the *bare*
baseline: the same trajectory, the same contacts, only ``mj_step`` and the two array writes.
The figure of SYSTEM.md §10 is (simulated s / wall s of the closed loop) ÷ (the same of bare
stepping), in the same process, median of ``--repeats`` alternating runs (bare, compiled,
reference, …); the same ratio of CPU (thread) time is printed too, as it is less disturbed by
other processes on a shared machine. Every variant must end with the object at the same place
(checked here too: the compiled paths are bit-exact with the references).
Then a breakdown of the per-tick CPU cost of each part, measured on the grasped object.
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from myotact.bench import Bench  # noqa: E402
from myotact.config import Config  # noqa: E402
from myotact.devices.bench import BenchDevice  # noqa: E402

from myotact.control import Controller  # noqa: E402
from myotact.control.fast import FastController  # noqa: E402
from myotact.study import fastloop  # noqa: E402
from myotact.study.scoring import ScoringGeometry, TrialScorer  # noqa: E402


def min_jerk(a, b, n):
    tau = np.arange(1, n + 1) / n
    s = tau ** 3 * (10 - 15 * tau + 6 * tau * tau)
    return a + s[:, None] * (b - a)


def script(bench: Bench, rng: np.random.Generator):
    """Wrist targets (n, 3) and raw sEMG (n, 2) of the scripted trial."""
    g = bench.geometry
    pts = [(bench.data.mocap_pos[0].copy(), 0, 0.0, 0.0)]
    segs = []

    def go(target, speed, flex=0.0, ext=0.0, settle_s=0.0):
        a = pts[-1][0]
        n = max(1, int(math.ceil(np.linalg.norm(target - a) / speed / 0.001)))
        segs.append((min_jerk(a, np.asarray(target, float), n), flex, ext))
        if settle_s:
            segs.append((np.repeat(np.asarray(target, float)[None], int(settle_s * 1000), 0),
                         flex, ext))
        pts.append((np.asarray(target, float), n, flex, ext))

    go(g.pregrasp_pos, 0.25)
    go(g.grasp_pos, 0.08, settle_s=0.05)
    go(g.grasp_pos, 1.0, flex=0.5, settle_s=0.7)                    # close
    go(g.grasp_pos + [0, 0, 0.10], 0.12)
    go(g.place_pos + [0, 0, 0.10], 0.15)
    go(g.place_pos + [0, 0, -0.002], 0.08, settle_s=0.1)
    go(g.place_pos + [0, 0, -0.002], 1.0, ext=0.8, settle_s=0.4)   # open
    go(g.place_pos - 0.07 * g.approach_dir, 0.1)
    go(g.place_pos - 0.07 * g.approach_dir + [0, 0, 0.08], 0.1, settle_s=0.3)
    path = np.concatenate([s[0] for s in segs])
    act = np.concatenate([np.repeat([[s[1], s[2]]], len(s[0]), 0) for s in segs])
    # raw sEMG: white noise with an amplitude following the activation (envelope ≈ activation)
    emg = act * rng.standard_normal(act.shape) / math.sqrt(2 / math.pi) + \
        1e-4 * rng.standard_normal(act.shape)
    return path, emg


def closed_loop(cfg, condition, seed, path, emg, period):
    bench = Bench(cfg, seed=seed)
    ctrl = Controller(cfg, condition)
    dev = BenchDevice(bench, None)
    dev.push_emg(emg)
    d = bench.data
    n = len(path)
    rec_mocap = np.empty((n, 3))
    rec_ctrl = np.empty(n)
    rows = path.tolist()
    t0 = time.perf_counter()
    for k in range(n):
        if k % period == 0:
            bench.set_wrist_target(rows[k])
        dev.write(ctrl.step(dev.read()))
        rec_mocap[k] = d.mocap_pos[0]      # recording for the bare replay (not timed below)
        rec_ctrl[k] = d.ctrl[0]
    wall = time.perf_counter() - t0
    return bench, wall, rec_mocap, rec_ctrl


def closed_loop_timed(cfg, condition, seed, path, emg, period, cls=FastController,
                      compiled=True, fused=False):
    bench = Bench(cfg, seed=seed, compiled=compiled)
    ctrl = cls(cfg, condition)
    dev = BenchDevice(bench, None)
    dev.push_emg(emg)
    rows = path.tolist()
    step, read, write, target = ctrl.step, dev.read, dev.write, bench.set_wrist_target
    tick = dev.tick
    c0, t0 = time.thread_time(), time.perf_counter()
    if fused == "trial loop":
        n = len(rows)
        tap = fastloop.SensorTap(bench)
        rec = np.zeros((len(fastloop.REC_FIELDS), n))
        flags = [np.zeros(n, np.int8) for _ in range(3)]
        scorer = TrialScorer(ScoringGeometry.from_bench(bench, cfg.study))
        ticks = fastloop.CompiledTicks(bench, ctrl, scorer, rec, *flags, np.empty((n, tap.n)),
                                       tap, 2.0 / 3.0 - 1e-9)
        k = 0
        while k < n:
            target(rows[k])
            k, _ = ticks.run(k, min(period, n - k), emg[k:k + period])
        ticks.finish()
    elif fused:
        for k in range(len(rows)):
            if k % period == 0:
                target(rows[k])
            tick(ctrl)
    else:
        for k in range(len(rows)):
            if k % period == 0:
                target(rows[k])
            write(step(read()))
    return bench, time.perf_counter() - t0, time.thread_time() - c0


def bare(cfg, seed, rec_mocap, rec_ctrl):
    bench = Bench(cfg, seed=seed)
    m, d = bench.model, bench.data
    mocap = d.mocap_pos
    ctrl = d.ctrl
    c0, t0 = time.thread_time(), time.perf_counter()
    for k in range(len(rec_ctrl)):
        mocap[0] = rec_mocap[k]
        ctrl[0] = rec_ctrl[k]
        mujoco.mj_step(m, d)
    return bench, time.perf_counter() - t0, time.thread_time() - c0


def bare_batched(cfg, seed, n):
    """mj_step(m, d, n) in C from the reset state (hand still, object in the bin)."""
    bench = Bench(cfg, seed=seed)
    t0 = time.perf_counter()
    mujoco.mj_step(bench.model, bench.data, n)
    return time.perf_counter() - t0


def per_call_us(fn, n=5000):
    """CPU time per call (thread time: robust against other processes on a shared machine)."""
    t0 = time.thread_time()
    for _ in range(n):
        fn()
    return (time.thread_time() - t0) / n * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--condition", default="tactile", choices=("standard", "tactile"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--period", type=int, default=10,
                    help="ticks between two wrist targets (default 10, a study's policy period)")
    args = ap.parse_args()
    cfg = Config.default()
    rng = np.random.default_rng(args.seed)
    b0 = Bench(cfg, seed=args.seed)
    path, emg = script(b0, rng)
    n = len(path)
    bench, _, rec_mocap, rec_ctrl = closed_loop(cfg, args.condition, args.seed, path, emg,
                                                args.period)
    tr = bench.truth()
    g = bench.geometry
    placed = np.linalg.norm(tr.object_pos[:2] - g.end_bin_centre[:2]) < 0.01 and \
        abs(tr.object_pos[2] - g.object_place_pos[2]) < 0.003
    print(f"machine: {platform.machine()} {platform.processor() or ''} "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; mujoco {mujoco.__version__}, "
          f"python {platform.python_version()}")
    print(f"trial: {n} ticks ({n / 1000:.2f} s simulated), condition {args.condition}, "
          f"object placed in the end bin: {placed}; warnings: {bench.warnings() or 'none'}")

    variants = {            # name: (controller, compiled bench, device.tick)
        "compiled trial loop": (FastController, True, "trial loop"),
        "fused device.tick": (FastController, True, True),
        "all compiled": (FastController, True, False),
        "reference controller": (Controller, True, False),
        "reference bench": (FastController, False, False),
        "both references": (Controller, False, False),
    }
    walls = {"bare": [], **{k: [] for k in variants}}
    cpus = {k: [] for k in walls}
    finals = {}
    for _ in range(args.repeats):
        _, w, c = bare(cfg, args.seed, rec_mocap, rec_ctrl)
        walls["bare"].append(w)
        cpus["bare"].append(c)
        for name, (cls, compiled, fused) in variants.items():
            b, w, c = closed_loop_timed(cfg, args.condition, args.seed, path, emg, args.period,
                                        cls, compiled, fused)
            walls[name].append(w)
            cpus[name].append(c)
            finals[name] = b.object_pose()[0].tolist()
    if len({tuple(v) for v in finals.values()}) != 1:
        sys.exit(f"the compiled and the reference paths ended differently: {finals}")
    med = statistics.median
    wb, cb = med(walls["bare"]), med(cpus["bare"])
    wbb = med(bare_batched(cfg, args.seed, n) for _ in range(args.repeats))
    rt_b = n / 1000 / wb
    print(f"bare mj_step (replayed inputs):   {n / wb:7.0f} steps/s  {wb / n * 1e6:6.1f} µs/tick "
          f"wall, {cb / n * 1e6:5.1f} µs CPU  (real-time factor {rt_b:.1f})")
    for name in variants:
        wc, cc = med(walls[name]), med(cpus[name])
        rt_c = n / 1000 / wc
        print(f"closed loop, {name:20s}: {n / wc:7.0f} steps/s  {wc / n * 1e6:6.1f} "
              f"µs/tick wall, {cc / n * 1e6:5.1f} µs CPU  (real-time factor {rt_c:.1f})")
        print(f"RATIO closed/bare ({name}) = {rt_c / rt_b:.3f} wall-clock, {cb / cc:.3f} CPU "
              f"time   (SYSTEM.md §10 target ≥ 0.5, goal 0.8)")
    print(f"(for reference: mj_step(m, d, n) in C, object resting in the bin: "
          f"{wbb / n * 1e6:.1f} µs/tick wall)")

    # breakdown on the grasped object (the contact-rich state of most of a trial)
    bench2, *_ = closed_loop_timed(cfg, args.condition, args.seed, path[:2500], emg[:2500],
                                   args.period)
    ref2, *_ = closed_loop_timed(cfg, args.condition, args.seed, path[:2500], emg[:2500],
                                 args.period, compiled=False)
    ctrl = Controller(cfg, args.condition)
    fast = FastController(cfg, args.condition)
    dev = BenchDevice(bench2, lambda t: (0.0, 0.0))
    m, d = bench2.model, bench2.data
    frame = dev.read()
    cmd = ctrl.step(frame)
    full = bench2.state()
    target = d.mocap_pos[0].tolist()
    hand = bench2.proprioception().wrist_pos
    free = (hand + [0.0, 0.0, 0.0005]).tolist()       # < 2 mm ahead of the hand: free motion
    lead_mm = np.linalg.norm(np.asarray(target) - hand) * 1e3
    parts = {
        "mj_step (grasp held)": lambda: mujoco.mj_step(m, d),
        f"bench.set_wrist_target, {lead_mm:.1f} mm lead (compiled)":
            lambda: bench2.set_wrist_target(target),
        f"bench.set_wrist_target, {lead_mm:.1f} mm lead (reference)":
            lambda: ref2.set_wrist_target(target),
        "  … free motion (compiled)": lambda: bench2.set_wrist_target(free),
        "  … free motion (reference)": lambda: ref2.set_wrist_target(free),
        "bench.sensor_volts (compiled)": bench2.sensor_volts,
        "bench.sensor_volts (reference)": ref2.sensor_volts,
        "device.read (sEMG + volts + frame)": dev.read,
        "controller.step (reference)": lambda: ctrl.step(frame),
        "controller.step (compiled)": lambda: fast.step(frame),
        "bench.set_motor (compiled)": lambda: bench2.set_motor(cmd.motor),
        "bench.set_motor (reference)": lambda: ref2.set_motor(cmd.motor),
    }
    print("per-tick CPU cost of each part (µs, grasped object):")
    for name, fn in parts.items():
        for b in (bench2, ref2):      # the same state for every part: physics, sensors
            b.set_state(full)         # recomputed, the fabric settled, the arm's limit released
        print(f"  {name:44s} {per_call_us(fn, 3000):6.1f}")
    print(f"  (contacts {d.ncon}, constraint rows {d.nefc})")


if __name__ == "__main__":
    main()
