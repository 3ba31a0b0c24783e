"""Replay speed (SYSTEM.md §10: ≤ 50 µs per tick, CSV I/O included) and the step alone.

    PYTHONPATH=src python benchmarks/bench_replay.py [--seconds 60] [--repeat 3]

Prints, for 60 s of signals at 1 kHz (the bundled example's generator, raw sEMG):
- `myotact replay` end to end (read CSV, controller, write CSV): wall ÷ ticks, best of N;
- its parts: read, controller, write;
- `Controller.step` alone, per tick (perf_counter_ns round each call: p50, p99), with the
  envelope per tick (raw sEMG in) and with envelopes in (emg.envelope = false), both conditions;
- the ratio of the replay's block-wise envelope to the per-tick envelope, same run.
"""
from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from myotact.config import Config
from myotact.control import Controller
from myotact.devices.replay import (example_signals, read_replay_csv, replay_arrays,
                                    replay_file, write_input_csv, write_replay_csv)
from myotact.signals import SensorFrame


def machine() -> str:
    cpu = "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()}; load average {load} (shared machine)")


def step_costs(cfg, condition, data) -> np.ndarray:
    ctrl = Controller(cfg, condition)
    step = ctrl.step
    frames = [SensorFrame(*r) for r in zip(data.t.tolist(), data.emg_flexor.tolist(),
                                           data.emg_extensor.tolist(), data.pressure.tolist(),
                                           data.contact_raw.tolist())]
    ns = time.perf_counter_ns
    out = np.empty(len(frames))
    for i, f in enumerate(frames):
        a = ns()
        step(f)
        out[i] = ns() - a
    return out / 1000.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    cfg = Config.default()
    data = example_signals(duration_s=args.seconds, seed=1)
    n = len(data)
    print(f"machine: {machine()}")
    print(f"signals: {args.seconds:g} s at 1 kHz = {n} ticks, raw sEMG (emg.envelope = true)\n")
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "in.csv"
        dst = Path(d) / "out.csv"
        write_input_csv(src, data)
        for condition in ("standard", "tactile"):
            best = {"read": 1e9, "control": 1e9, "write": 1e9, "total": 1e9}
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                inp = read_replay_csv(src, cfg)
                t1 = time.perf_counter()
                frames = replay_arrays(inp, cfg, condition)
                t2 = time.perf_counter()
                write_replay_csv(dst, frames)
                t3 = time.perf_counter()
                del frames
                t4 = time.perf_counter()
                replay_file(src, dst, cfg, condition)      # what `myotact replay` runs
                t5 = time.perf_counter()
                for k, v in (("read", t1 - t0), ("control", t2 - t1), ("write", t3 - t2),
                             ("total", t5 - t4)):
                    best[k] = min(best[k], v)
            us = {k: v / n * 1e6 for k, v in best.items()}
            print(f"replay {condition:8s}: {us['total']:5.1f} µs/tick incl. CSV I/O "
                  f"(replay_file, streaming; parts measured apart: read {us['read']:.1f}, "
                  f"controller {us['control']:.1f}, write {us['write']:.1f}); "
                  f"best of {args.repeat}")
    print()
    env_cfg = cfg.replace(emg={"envelope": False})
    env_data = type(data)(data.t, *__import__("myotact.control", fromlist=["EnvelopeFilter"])
                          .EnvelopeFilter(cfg).process(
                              np.column_stack([data.emg_flexor, data.emg_extensor])).T,
                          data.pressure, data.contact_raw)
    for label, c, dd in (("raw sEMG, envelope per tick", cfg, data),
                         ("envelopes in (envelope off)", env_cfg, env_data)):
        for condition in ("standard", "tactile"):
            # the quietest of `repeat` runs (lowest median): a shared machine preempts
            us = min((step_costs(c, condition, dd) for _ in range(args.repeat)),
                     key=lambda a: float(np.median(a)))
            print(f"step alone, {label}, {condition:8s}: p50 {np.percentile(us, 50):.2f} µs, "
                  f"p99 {np.percentile(us, 99):.2f} µs, mean {us.mean():.2f} µs")
    # block-wise vs per-tick envelope, same run
    from myotact.control import EnvelopeFilter
    x = np.column_stack([data.emg_flexor, data.emg_extensor])
    block, tick = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        EnvelopeFilter(cfg).process(x)
        t1 = time.perf_counter()
        st = EnvelopeFilter(cfg).step
        for a, b in x.tolist():
            st(a, b)
        t2 = time.perf_counter()
        block.append(t1 - t0)
        tick.append(t2 - t1)
    print(f"\nenvelope: block-wise {min(block) / n * 1e6:.2f} µs/tick, per tick "
          f"{min(tick) / n * 1e6:.2f} µs/tick (ratio {min(tick) / min(block):.0f}x, best of "
          f"{args.repeat})")


if __name__ == "__main__":
    main()
