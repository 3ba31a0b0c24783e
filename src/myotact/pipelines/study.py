"""The simulated study, whole: its sessions on Dask, then tables, stats, report and run.json.

    from myotact.pipelines.study import run_study
    run = run_study("myotact-study", participants=16, trials=20, seed=0, workers=0)

``workers = 0``: a ``LocalCluster`` with one worker process per core; ``workers = 1`` (or 0 on a
1-core machine): the sessions one after another in this process, no cluster; ``scheduler``: an
existing Dask cluster (its workers must see ``out_dir``, e.g. a shared file system);
``engine="inline"``: in this process whatever ``workers`` says (the benchmarks' baseline).
"""
from __future__ import annotations

import contextlib
import json
import time
from pathlib import Path
from typing import Any, Sequence

from myotact.config import Config
from myotact.pipelines.finish import finish_study
from myotact.study.progress import SessionProgress
from myotact.study.recording import SessionReader
from myotact.study.runner import (StudyError, check_run_args, default_workers, plan_study,
                                  run_jobs, session_client, terminate_raises)

__all__ = ["run_study", "StudyError"]


def _previous_run(out: Path) -> dict | None:
    try:
        return json.loads((out / "run.json").read_text())
    except (OSError, ValueError):
        return None


def run_study(out_dir: str | Path = "myotact-study", *, participants: int | None = None,
              trials: int | None = None, seed: int = 0, workers: int | None = None,
              scheduler: str | None = None,
              conditions: str | Sequence[str] = ("standard", "tactile"),
              config: Config | None = None, progress: bool = True, console: Any = None,
              permutations: int = 10000, report: bool = True, engine: str = "dask",
              interval_s: float = 30.0) -> dict:
    """Run (or resume) the study in ``out_dir``; returns the contents of run.json.

    Resuming a finished study (nothing left to run) rebuilds the tables, stats and report but
    keeps run.json's ``wall_s`` and ``workers`` of the run that simulated it.
    """
    wall0 = time.perf_counter()
    cfg = config if config is not None else Config.default()
    w = workers if workers is not None else cfg.study.workers
    check_run_args(trials=1 if trials is None else trials, seed=seed, workers=workers,
                   scheduler=scheduler)
    if engine not in ("dask", "inline"):
        raise ValueError(f"engine {engine!r}: expected 'dask' or 'inline'")
    with contextlib.ExitStack() as hold:      # the folder's lock, for the whole run
        plan = plan_study(out_dir, participants=participants, trials=trials, seed=seed,
                          conditions=conditions, config=cfg, hold=hold)
        known = [float(SessionReader(p).meta.get("simulated_s", 0.0)) for p in plan.done]
        versions = None
        previous = _previous_run(plan.out)
        n_workers = 1 if engine == "inline" else (default_workers() if not w else int(w))
        if plan.jobs:
            with terminate_raises(), SessionProgress(
                    total=plan.participants, done=len(plan.done), trials=plan.trials,
                    workers=n_workers, config=plan.config, console=console, enabled=progress,
                    interval_s=interval_s, known_session_s=known) as bar:
                if engine == "inline":
                    results = run_jobs(plan.jobs, None, on_event=bar.on_event,
                                       on_result=bar.on_result, tick=bar.tick)
                else:
                    with session_client(w, scheduler) as client:
                        if scheduler:
                            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
                            bar.workers = n_workers
                        results = run_jobs(plan.jobs, client, on_event=bar.on_event,
                                           on_result=bar.on_result, tick=bar.tick)
            versions = results[0]["versions"] if results else None
            wall_s = time.perf_counter() - wall0
        elif previous is not None and isinstance(previous.get("wall_s"), (int, float)):
            wall_s = float(previous["wall_s"])     # a finished study: keep the run that made it
            n_workers = int(previous.get("workers", n_workers))
            versions = previous.get("versions")
        else:
            wall_s = time.perf_counter() - wall0
        return finish_study(plan.out, seed=seed, workers=n_workers, wall_s=wall_s, config=cfg,
                            permutations=permutations, report=report, versions=versions,
                            conditions=plan.conditions)
