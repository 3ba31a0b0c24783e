"""Wall time of a small simulated study, and its ratio to the bare physics of the same steps.

    PYTHONPATH=src python benchmarks/bench_study.py [--participants 2] [--trials 2]
        [--workers 1] [--seed 0] [--out DIR] [--full-practice]

Runs ``run_study`` in a fresh folder (sessions, tables, stats; then the report, timed
separately: its cost does not grow with the study), then, in the same run, times bare ``mujoco.mj_step`` of
the very model that was simulated (``/meta/model_xml`` of a session) for a sample of steps, and
prints: steps, simulated seconds, wall time, bare-physics steps/s, the bare-physics time of the
study's steps (one core), and the ratios

* ``wall / bare``          — the study's wall time ÷ the bare-physics time on one core;
* ``wall × workers / bare`` — per core (what §10's "≤ 2 ×" compares on a busy 2-core machine);
* ``bare / whole``         — SYSTEM.md §10's "a study, whole command" ratio: the bare-physics
  time ÷ the study's wall time plus the report's (1 worker: target ≥ 0.5).

Without ``--full-practice`` the practice phases are shortened (practice with vision: one success
at most 60 s; without vision: 60 s) so that the small study is dominated by its recorded trials.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import h5py
import mujoco

from myotact.config import Config
from myotact.pipelines.study import run_study


def bare_steps_per_s(model_xml: str, n: int = 200_000, repeats: int = 3) -> float:
    model = mujoco.MjModel.from_xml_string(model_xml)
    data = mujoco.MjData(model)
    best = 0.0
    for _ in range(repeats):
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(model, data)
        best = max(best, n / (time.perf_counter() - t0))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--participants", type=int, default=2)
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--full-practice", action="store_true")
    ap.add_argument("--existing", type=Path, default=None,
                    help="measure the bare physics of an existing study folder (its run.json)")
    args = ap.parse_args()

    cfg = Config.default()
    if not args.full_practice:
        cfg = cfg.replace(study={"practice_vision_successes": 1, "practice_vision_max_s": 60.0,
                                 "practice_blind_s": 60.0})
    tmp = None
    before = None
    report_s = None
    if args.existing is None:
        from myotact.bench import Bench
        before = bare_steps_per_s(Bench(cfg, seed=0).model_xml())
    if args.existing is not None:
        out = args.existing
        run = json.loads((out / "run.json").read_text())
    else:
        out = args.out or Path(tempfile.mkdtemp(prefix="bench-study-"))
        tmp = None if args.out else out
        run = run_study(out, participants=args.participants, trials=args.trials,
                        seed=args.seed, workers=args.workers, config=cfg, progress=False,
                        permutations=999, report=False)
        t0 = time.perf_counter()
        from myotact.report import build_report
        build_report(out)
        report_s = time.perf_counter() - t0
        print(f"report.html + figures: {report_s:.1f} s (not in the wall time below)")
    session = sorted((out / "sessions").glob("*.h5"))[0]
    with h5py.File(session) as f:
        xml = f["meta/model_xml"][()].decode()
    rate = bare_steps_per_s(xml)
    if before is not None:               # the machine is shared: bare physics before and after
        print(f"bare mj_step before the study: {before:,.0f}, after: {rate:,.0f} steps/s")
        rate = 0.5 * (before + rate)
    bare_s = run["steps"] / rate
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"mujoco {mujoco.__version__}")
    print(f"study: {run['participants']} participants x {run['trials']} trials, "
          f"{run['workers']} workers")
    print(f"steps {run['steps']}, simulated {run['simulated_s']:.1f} s, wall {run['wall_s']:.1f} s"
          f" ({run['simulated_s'] / run['wall_s']:.2f} x real time)")
    print(f"bare mj_step (mean): {rate:,.0f} steps/s -> {bare_s:.1f} s for the study's steps (1 core)")
    print(f"wall / bare = {run['wall_s'] / bare_s:.2f}; "
          f"wall x workers / bare = {run['wall_s'] * run['workers'] / bare_s:.2f}")
    if report_s is not None:             # SYSTEM.md §10: the whole command, report included
        whole = run["wall_s"] + report_s
        print(f"whole command (study + report {report_s:.1f} s) {whole:.1f} s: "
              f"bare / whole = {bare_s / whole:.3f} (the §10 ratio, per worker: "
              f"{bare_s / (whole * run['workers']):.3f})")
    if tmp is not None:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
