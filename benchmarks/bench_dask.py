"""Sessions per minute on Dask with 1 and 2 workers, and Dask's overhead against the same
sessions run one after another in this process — all in one run, so that the machine's load
biases the three alike.

    PYTHONPATH=src python benchmarks/bench_dask.py [--participants 2] [--trials 20] [--seed 0]
        [--repeats 1]

Runs the same study (default config: the default session length, calibration and practice
included) three ways in fresh folders: ``engine="inline"`` (no Dask), a ``LocalCluster`` of 1
worker, and one of 2 workers; the cluster's start and close are inside the timed span. Checks
that the three give identical trials.csv, then prints wall times, sessions per minute, and

* ``overhead = wall(Dask, 1 worker) / wall(inline) − 1``  (target ≤ 5 %);
* ``speed-up = wall(Dask, 1 worker) / wall(Dask, 2 workers)``;
* the fixed cost of Dask alone: a ``LocalCluster`` of 1 worker started, one empty task run and
  the cluster closed, as a share of the inline wall time (what Dask adds per run, independent
  of the machine's load during the sessions);
* the same overhead in CPU seconds (this process and its finished children, i.e. the local
  cluster's workers, from ``getrusage``), which a loaded machine biases less than wall time.

With ``--repeats R`` the three are run R times, interleaved, and the medians are printed.

``--per-session`` measures instead what Dask costs inside a session, robust to a loaded
machine: one participant's session run R times in this process and R times in a running
local worker (default config, and with the worker's statistical profiler off), interleaved, and
the CPU seconds of the whole process that ran it (all its threads: the worker's event loop,
heartbeats and profiler included) over the session. ``--no-practice`` drops the practice
phases (shorter sessions of the same trial loop).
"""
from __future__ import annotations

import argparse
import contextlib
import os
import platform
import resource
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from myotact.config import Config
from myotact.pipelines.study import run_study
from myotact.study.runner import dask_client


def cpu_s() -> float:
    """CPU seconds of this process and of its children that have ended (the cluster's)."""
    t = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        r = resource.getrusage(who)
        t += r.ru_utime + r.ru_stime
    return t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--participants", type=int, default=2)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--per-session", action="store_true",
                    help="interleaved per-session CPU, in this process vs in a Dask worker")
    ap.add_argument("--no-practice", action="store_true", help="sessions without practice")
    args = ap.parse_args()
    cfg = Config.default()
    if args.no_practice:
        cfg = cfg.replace(study={"practice_vision_successes": 0, "practice_blind_s": 0.0})
    if args.per_session:
        per_session(cfg, args)
        return
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; load average at start {os.getloadavg()}")
    print(f"study: {args.participants} participants × {args.trials} trials, seed {args.seed}, "
          "default config")
    # one local worker runs in this process (runner.session_client): the 1-worker cluster is
    # built here and given as a scheduler
    ways = (("inline", dict(engine="inline")), ("dask-1", dict(cluster=1)),
            ("dask-2", dict(workers=2)))
    walls: dict[str, list[float]] = {k: [] for k, _ in ways}
    cpus: dict[str, list[float]] = {k: [] for k, _ in ways}
    tables = {}
    root = Path(tempfile.mkdtemp(prefix="bench_dask_"))
    try:
        for r in range(args.repeats):
            for name, kw in ways:
                out = root / f"{name}-{r}"
                t0, c0 = time.perf_counter(), cpu_s()
                with contextlib.ExitStack() as stack:
                    if "cluster" in kw:
                        client = stack.enter_context(dask_client(kw["cluster"]))
                        kw = dict(scheduler=client.scheduler.address)
                    run = run_study(out, participants=args.participants, trials=args.trials,
                                    seed=args.seed, config=cfg, progress=False,
                                    permutations=0, report=False, **kw)
                walls[name].append(time.perf_counter() - t0)
                cpus[name].append(cpu_s() - c0)
                tables.setdefault(name, (out / "trials.csv").read_text())
                print(f"  {name:<7} run {r}: {walls[name][-1]:7.1f} s wall, "
                      f"{cpus[name][-1]:7.1f} CPU s, {run['simulated_s']:.0f} simulated s, load "
                      f"{os.getloadavg()[0]:.1f}", flush=True)
                shutil.rmtree(out / "sessions")
        assert len(set(tables.values())) == 1, "the three ways gave different trials.csv"
        med = {k: statistics.median(v) for k, v in walls.items()}
        for k, w in med.items():
            print(f"{k:<7} {w:7.1f} s wall: {args.participants / w * 60:.2f} sessions/min")
        print(f"overhead of Dask (1 worker vs inline): {med['dask-1'] / med['inline'] - 1:+.1%}")
        print(f"speed-up with 2 workers: {med['dask-1'] / med['dask-2']:.2f}×")
        t0 = time.perf_counter()
        with dask_client(1) as client:
            client.submit(sum, [1, 2]).result()
        fixed = time.perf_counter() - t0
        print(f"fixed cost of a local cluster (start, one task, close): {fixed:.1f} s = "
              f"{fixed / med['inline']:.1%} of the inline wall time")
        cmed = {k: statistics.median(v) for k, v in cpus.items()}
        print(f"CPU s: inline {cmed['inline']:.1f}, Dask 1 worker {cmed['dask-1']:.1f}, "
              f"2 workers {cmed['dask-2']:.1f}; overhead in CPU (1 worker vs inline): "
              f"{cmed['dask-1'] / cmed['inline'] - 1:+.1%}")
        print(f"load average at end {os.getloadavg()}; identical trials.csv: yes")
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _session_cpu(job) -> tuple[float, float]:
    """CPU seconds of the whole process (all threads) and wall seconds over one session."""
    from myotact.study.runner import session_task
    r0, t0 = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
    session_task(job)
    r1 = resource.getrusage(resource.RUSAGE_SELF)
    return (r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime, time.perf_counter() - t0)


def per_session(cfg: Config, args) -> None:
    import logging

    import dask
    from distributed import Client, LocalCluster

    from myotact.study.runner import plan_study

    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; per-session CPU, {args.trials} trials"
          f"{', no practice' if args.no_practice else ''}, {args.repeats} interleaved repeats")
    ways = {"inline": None}
    for name, conf in (("dask", {}), ("dask, no profiler",
                                      {"distributed.worker.profile.enabled": False})):
        with dask.config.set(conf):
            cl = LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                              dashboard_address=None, silence_logs=logging.CRITICAL)
        ways[name] = (cl, Client(cl))
    cpu: dict[str, list[float]] = {k: [] for k in ways}
    root = Path(tempfile.mkdtemp(prefix="bench_dask_"))
    try:
        for r in range(args.repeats):
            for name, way in ways.items():
                job = plan_study(root / f"{name}-{r}", participants=2, trials=args.trials,
                                 seed=args.seed, config=cfg).jobs[0]
                c, w = (_session_cpu(job) if way is None
                        else way[1].submit(_session_cpu, job, pure=False).result())
                cpu[name].append(c)
                print(f"  run {r} {name:<18} {c:6.1f} CPU s, {w:6.1f} s wall, load "
                      f"{os.getloadavg()[0]:.1f}", flush=True)
    finally:
        for way in ways.values():
            if way is not None:
                way[1].close()
                way[0].close()
        shutil.rmtree(root, ignore_errors=True)
    base = statistics.median(cpu["inline"])
    for name, v in cpu.items():
        print(f"{name:<18} median {statistics.median(v):6.1f} CPU s per session"
              + ("" if name == "inline" else
                 f"  overhead {statistics.median(v) / base - 1:+.1%}"))


if __name__ == "__main__":
    main()
