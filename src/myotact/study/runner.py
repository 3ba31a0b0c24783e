"""The simulated between-subjects study: cohort, parallel sessions, tables, stats, report.

    from myotact.study.runner import run_study
    run = run_study("myotact-study", participants=16, trials=20, seed=0, workers=0)

* The cohort is :func:`myotact.participants.draw_cohort` (balanced randomisation from the seed).
* One participant per task in a process pool (``workers = 0``: all cores); each session draws
  its randomness only from its participant's seed, so the results do not depend on the number
  of workers or on the order in which sessions finish.
* Resumable: a finished session (``/meta`` attr ``finished``) of the same seed and config is
  kept; an unfinished one (the run was interrupted) is removed and run again from its start, so
  an interrupted and resumed study gives the same files as an uninterrupted one. A session of
  another seed or config in the folder is an error (use another ``--out``).
* Then ``trials.csv``, ``participants.csv`` (:mod:`.metrics`), ``stats.json``
  (:func:`myotact.stats.analyse`), ``report.html`` + ``figures/``
  (:func:`myotact.report.build_report`) and ``run.json``.
"""
from __future__ import annotations

import contextlib
import json
import math
import multiprocessing as mp
import os
import signal
import threading
import time
import warnings
from pathlib import Path
from typing import Any, Callable

from myotact import __version__
from myotact.config import Config

__all__ = ["StudyError", "run_study", "default_workers", "finish_study"]


class StudyError(RuntimeError):
    """The study cannot run or resume as asked; the message names the file or value."""


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _check_existing(path: Path, participant, seed: int, trials: int, config_text: str) -> bool:
    """True if ``path`` is a finished session of this study (keep it); removes an unfinished
    one; raises StudyError for a session of another study."""
    from myotact.study.recording import SessionFileError, SessionReader
    try:
        r = SessionReader(path)
    except SessionFileError:
        broken = path.with_name(path.name + ".broken")
        path.replace(broken)          # unreadable (e.g. killed while created): keep it aside
        warnings.warn(f"{path}: unreadable session moved to {broken.name}; it is run again")
        return False
    m = r.meta
    for k, want in (("seed", seed), ("participant", participant.id),
                    ("condition", participant.condition)):
        if m.get(k) != want:
            raise StudyError(f"{path}: recorded with {k} = {m.get(k)!r}, this study has "
                             f"{want!r}; resume only with the same --seed and --participants, "
                             "or choose another --out")
    if m.get("study_config", config_text) != config_text:
        raise StudyError(f"{path}: recorded with another configuration; choose another --out")
    if r.finished:
        if len(r.trials()) != trials:
            raise StudyError(f"{path}: has {len(r.trials())} trials, this study asks for "
                             f"{trials}; choose another --out")
        return True
    path.unlink()                     # interrupted: run this participant again from the start
    return False


def run_study(out_dir: str | Path = "myotact-study", *, participants: int | None = None,
              trials: int | None = None, seed: int = 0, workers: int | None = None,
              config: Config | None = None, progress: bool = True, console=None,
              permutations: int = 10000, report: bool = True,
              on_session: Callable[[str], None] | None = None) -> dict:
    """Run (or resume) the study in ``out_dir``; returns the contents of run.json."""
    from myotact.participants import draw_cohort
    from myotact.study.metrics import parse_failed_sensors

    wall0 = time.perf_counter()
    cfg = config if config is not None else Config.default()
    sc = cfg.study
    n = sc.participants if participants is None else int(participants)
    n_trials = sc.trials if trials is None else int(trials)
    if n < 2 or n % 2:
        raise StudyError(f"--participants {n}: a balanced study needs an even number ≥ 2")
    if n_trials < 1:
        raise StudyError(f"--trials {n_trials}: expected at least 1")
    w = workers if workers is not None else sc.workers
    w = default_workers() if not w else int(w)
    if w < 1:
        raise StudyError(f"--workers {w}: expected ≥ 1 (0 = all cores)")
    out = Path(out_dir)
    sessions = out / "sessions"
    sessions.mkdir(parents=True, exist_ok=True)
    failed = parse_failed_sensors(sc.failed_sensors)
    run_cfg = cfg.replace(study={"participants": n, "trials": n_trials})
    config_text = run_cfg.to_toml(comments=False)

    cohort = draw_cohort(n, seed, run_cfg)
    for p in sessions.glob("*.part"):
        p.unlink()
    todo = []
    for part in cohort:
        path = sessions / f"{part.id}.h5"
        if path.exists() and _check_existing(path, part, seed, n_trials, config_text):
            continue
        todo.append(part)
    done_before = n - len(todo)

    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)
    columns = (TextColumn("{task.description:<13}"), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn())
    with Progress(*columns, console=console, disable=not progress, transient=False) as bar:
        t_part = bar.add_task("participants", total=n, completed=done_before)
        t_trial = bar.add_task("trials", total=n * n_trials, completed=done_before * n_trials)
        log = progress and not bar.console.is_terminal   # a log file: one line per session
        count = {"done": done_before}

        def session_done(pid: str) -> None:
            bar.advance(t_part)
            count["done"] += 1
            if log:
                el = time.perf_counter() - wall0
                k = count["done"] - done_before
                left = el / k * (n - count["done"]) if k else float("nan")
                bar.console.print(f"{pid} done: {count['done']}/{n} participants, "
                                  f"{el:.0f} s elapsed, about {left:.0f} s left")
            if on_session is not None:
                on_session(pid)

        if todo:
            _run_sessions(todo, run_cfg, seed, sessions, n_trials, failed, min(w, len(todo)),
                          lambda: bar.advance(t_trial), session_done)
    return finish_study(out, seed=seed, workers=w, wall_s=time.perf_counter() - wall0,
                        config=cfg, permutations=permutations, report=report)


def _run_sessions(todo, cfg, seed, sessions: Path, n_trials: int, failed, workers: int,
                  on_trial: Callable[[], None], on_done: Callable[[str], Any]) -> None:
    config_text = cfg.to_toml(comments=False)
    if workers == 1:
        from myotact.study.protocol import run_session
        from myotact.participants import Participant
        for part in todo:
            run_session(Participant(part.params), cfg, seed, sessions / f"{part.id}.h5", trials=n_trials,
                        failed=failed.get(part.id, frozenset()),
                        on_trial=lambda pid, i: on_trial(), study_config=config_text)
            on_done(part.id)
        return
    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager, _terminate_raises():
        queue = manager.Queue()
        pool = ctx.Pool(workers, initializer=_worker_init)
        try:
            running = {part.id: pool.apply_async(
                _session_task, (part.params, cfg, seed, str(sessions / f"{part.id}.h5"),
                                n_trials, failed.get(part.id, frozenset()), queue, config_text))
                for part in todo}
            while running:
                time.sleep(0.2)
                while not queue.empty():
                    queue.get_nowait()
                    on_trial()
                for pid in [pid for pid, res in running.items() if res.ready()]:
                    running.pop(pid).get()        # re-raise a worker's error here
                    on_done(pid)
            while not queue.empty():
                queue.get_nowait()
                on_trial()
        except BaseException:
            # an error, Ctrl-C or SIGTERM: stop the workers now; their unfinished sessions are
            # run again from the start by the next run in this folder
            pool.terminate()
            pool.join()
            raise
        pool.close()
        pool.join()


class StudyInterrupted(KeyboardInterrupt):
    """The study process got SIGTERM; raised in the main thread so that the workers stop."""


@contextlib.contextmanager
def _terminate_raises():
    """SIGTERM → :class:`StudyInterrupted` while the sessions run (main thread only), so a
    killed study stops its workers instead of leaving them running into the folder."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise StudyInterrupted(f"signal {signum}")

    before = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def _worker_init() -> None:
    """Workers leave Ctrl-C (SIGINT, sent to the whole process group) to the parent, which
    terminates them; SIGTERM keeps its default (terminate)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _session_task(params, config, seed, path, trials, failed, queue, config_text) -> dict:
    """Worker: one participant's whole session (module level, so it pickles)."""
    from myotact.participants import Participant
    from myotact.study.protocol import run_session

    participant = Participant(params)
    s = run_session(participant, config, seed, path, trials=trials, failed=failed,
                    on_trial=lambda pid, i: queue.put((pid, i)), study_config=config_text)
    return {"participant": s.participant, "simulated_s": s.simulated_s, "steps": s.steps}


def _json_safe(x: Any) -> Any:
    """NaN/inf → null (JSON has no NaN); containers recursively."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def finish_study(out_dir: str | Path, *, seed: int, workers: int, wall_s: float,
                 config: Config | None = None, permutations: int = 10000,
                 report: bool = True) -> dict:
    """Tables, stats.json, report (unless ``report`` is false) and run.json of a study folder
    whose sessions are done."""
    from myotact.study.metrics import study_tables, write_tables
    from myotact.study.recording import SessionReader

    out = Path(out_dir)
    paths = sorted((out / "sessions").glob("*.h5"))
    if not paths:
        raise StudyError(f"{out / 'sessions'}: no session files")
    readers = [SessionReader(p) for p in paths]
    unfinished = [str(r.path) for r in readers if not r.finished]
    if unfinished:
        raise StudyError(f"unfinished session(s): {', '.join(unfinished)}; run the study again "
                         "to complete them")
    trials_df, parts_df = study_tables(paths)
    write_tables(out, trials_df, parts_df)
    from myotact.report import build_report
    from myotact.stats import analyse

    # run.json first, so that the report shows the run's provenance
    run = {"software_version": __version__, "seed": int(seed),
           "participants": int(parts_df.shape[0]),
           "trials": int(trials_df.shape[0] // max(1, parts_df.shape[0])),
           "workers": int(workers), "wall_s": float(wall_s),
           "simulated_s": float(sum(float(r.meta.get("simulated_s", 0.0)) for r in readers)),
           "steps": int(sum(int(r.meta.get("steps", 0)) for r in readers))}
    (out / "run.json").write_text(json.dumps(run, indent=2) + "\n")
    notes = []
    try:
        res = analyse(parts_df, permutations=permutations, seed=seed)
    except Exception as exc:     # the sessions and tables stand; say what failed
        notes.append(f"stats.json not written: myotact.stats.analyse failed: {exc}")
    else:
        tmp = out / "stats.json.part"
        tmp.write_text(json.dumps(_json_safe(res.to_dict()), indent=2, allow_nan=False) + "\n")
        tmp.replace(out / "stats.json")
    if report:
        try:
            build_report(out)
        except Exception as exc:
            notes.append(f"report.html not built: {exc}; `myotact report {out}` rebuilds it")
    for note in notes:
        warnings.warn(note)
    return run
