"""Sessions of simulated studies on Dask: the cohort, resume, one task per participant's session.

    from myotact.study.runner import plan_study, run_jobs, dask_client
    plan = plan_study("myotact-study", participants=16, trials=20, seed=0)
    with dask_client(workers=0) as client:           # a LocalCluster, one worker per core
        results = run_jobs(plan.jobs, client)

* The cohort is :func:`myotact.participants.draw_cohort` (balanced randomisation from the seed,
  over the study's conditions).
* The unit of work is one participant's session (:func:`session_task`, a Dask task); each
  session draws its randomness only from its participant's seed, so the results do not depend
  on the number of workers, on which worker runs a session, or on a worker dying and the
  session being run again elsewhere.
* A session is written under ``sessions/.tmp/`` with a name of its own and renamed to
  ``sessions/<ID>.h5`` only once finished (atomic): a file ``<ID>.h5`` is always a whole
  session. Its trials are appended with the file opened ``r+``, so a worker orphaned by a killed
  run can never re-create a file that the resume removed.
* Resumable: a finished session of the same seed, condition and config is kept; anything under
  ``sessions/.tmp/`` is removed and its participant run again from the start. A session of
  another seed or config in the folder is an error (use another ``--out``).
* Finishing a study (tables, stats, report, run.json) composes layers above this one and lives
  in :mod:`myotact.pipelines`.
"""
from __future__ import annotations

import contextlib
import logging
import math
import os
import platform
import shutil
import signal
import threading
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import mujoco
import numpy as np

from myotact import __version__
from myotact.config import Config
from myotact.participants import Participant, draw_cohort
from myotact.study.metrics import parse_failed_sensors
from myotact.study.protocol import run_session
from myotact.study.recording import SessionFileError, SessionReader

__all__ = ["StudyError", "StudyInterrupted", "default_workers", "SessionJob", "StudyPlan",
           "plan_study", "parse_conditions", "check_run_args", "make_folder", "session_task",
           "run_jobs", "dask_client", "session_client", "LongestFirst", "folder_lock", "LOCK_FILE",
           "IMPLEMENTED_CONDITIONS", "PROGRESS_TOPIC", "TMP_DIR", "SEED_MAX",
           "assign_conditions"]

#: The condition names of SYSTEM.md §3.7.
CONDITION_NAMES = ("standard", "tactile", "feedback", "reflexes")
#: Those a simulated study can run: all of them (a participant never reads its condition).
IMPLEMENTED_CONDITIONS = CONDITION_NAMES
#: Dask event topic of the sessions' progress (simulated seconds so far).
PROGRESS_TOPIC = "myotact-session-progress"
#: Sessions in progress, under ``sessions/``.
TMP_DIR = ".tmp"

SEED_MAX = 2**63 - 1          # the largest seed: a signed 64-bit integer (HDF5 attr, CSV)


class StudyError(RuntimeError):
    """The study cannot run or resume as asked; the message names the file or value."""


class StudyInterrupted(KeyboardInterrupt):
    """The process got SIGTERM; raised in the main thread so that the cluster is closed."""


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def parse_conditions(text: str | Sequence[str]) -> tuple[str, ...]:
    """``"standard,tactile"`` → the tuple of names; 1–4 distinct names of SYSTEM.md §3.7, of
    which the participants implement :data:`IMPLEMENTED_CONDITIONS`."""
    names = tuple(s.strip() for s in (text.split(",") if isinstance(text, str) else text))
    shown = ",".join(names)
    if not 1 <= len(names) <= 4 or len(set(names)) != len(names) or "" in names:
        raise StudyError(f"--conditions {shown}: expected 1 to 4 distinct names of "
                         f"{', '.join(CONDITION_NAMES)}, separated by commas")
    for n in names:
        if n not in CONDITION_NAMES:
            raise StudyError(f"--conditions {shown}: {n!r} is not a condition; expected "
                             f"names of {', '.join(CONDITION_NAMES)}")
        if n not in IMPLEMENTED_CONDITIONS:
            raise StudyError(f"--conditions {shown}: {n!r} is a condition of SYSTEM.md §3.7 "
                             "that the simulated participants do not implement yet; "
                             f"available: {', '.join(IMPLEMENTED_CONDITIONS)}")
    return names


@dataclass(frozen=True)
class SessionJob:
    """One participant's session to run: everything a worker needs (it pickles)."""

    params: Any                   # myotact.participants.ParticipantParams
    condition: str                # the group the protocol assigned
    config: Config                # the study's config (participants and trials set)
    seed: int
    path: str                     # final path sessions/<ID>.h5
    trials: int
    failed: frozenset
    config_text: str
    study: str = ""               # a label of the study (the power sweep's N<N>-S<seed>)

    @property
    def participant(self) -> str:
        return self.params.participant_id


@dataclass
class StudyPlan:
    out: Path
    seed: int
    participants: int
    trials: int
    conditions: tuple[str, ...]
    config: Config                # the run's config
    jobs: list[SessionJob] = field(default_factory=list)
    done: list[Path] = field(default_factory=list)    # finished sessions kept from before

    @property
    def sessions(self) -> Path:
        return self.out / "sessions"


def assign_conditions(n: int, seed: int, conditions: Sequence[str]) -> tuple[str, ...]:
    """The balanced randomisation of participants 1…n into ``conditions``: n/k of each, in
    the order of a permutation drawn from its own generator of ``seed`` (the cohort's people
    do not depend on it)."""
    k = len(conditions)
    if k < 1 or n < 1 or n % k:
        raise StudyError(f"--participants {n}: a balanced study of {k} group(s) needs a "
                         f"multiple of {k}")
    conds = np.array([c for c in conditions for _ in range(n // k)])
    np.random.default_rng([int(seed) % 2**63, 2**32]).shuffle(conds)
    return tuple(str(c) for c in conds)


def _check_existing(path: Path, participant, condition: str, seed: int, trials: int,
                    config_text: str) -> bool:
    """True if ``path`` is a finished session of this study (keep it); moves an unreadable one
    aside or removes an unfinished one (old layout); raises StudyError for another study's."""
    try:
        r = SessionReader(path)
    except SessionFileError:
        broken = path.with_name(path.name + ".broken")
        path.replace(broken)
        warnings.warn(f"{path}: unreadable session moved to {broken.name}; it is run again")
        return False
    m = r.meta
    for k, want in (("seed", seed), ("participant", participant.id),
                    ("condition", condition)):
        if m.get(k) != want:
            raise StudyError(f"{path}: recorded with {k} = {m.get(k)!r}, this study has "
                             f"{want!r}; resume only with the same --seed, --participants and "
                             "--conditions, or choose another --out")
    if m.get("study_config", config_text) != config_text:
        raise StudyError(f"{path}: recorded with another configuration; choose another --out")
    if r.finished:
        if len(r.trials()) != trials:
            raise StudyError(f"{path}: has {len(r.trials())} trials, this study asks for "
                             f"{trials}; choose another --out")
        return True
    path.unlink()                     # unfinished (an older runner's layout): run it again
    return False


def check_run_args(*, trials: int, seed: int, workers: int | None = None,
                   scheduler: str | None = None, studies: int = 1) -> None:
    """The arguments shared by ``myotact study`` and ``myotact power``, or a StudyError.

    A seed is stored as a signed 64-bit HDF5 attribute (``/meta`` seed), in run.json and in
    the power sweep's studies.csv, so it is bounded to 0 … :data:`SEED_MAX`; the power sweep's
    ``studies`` seeds S … S+K−1 all are.
    """
    if trials < 1:
        raise StudyError(f"--trials {trials}: expected at least 1")
    last = seed + max(int(studies), 1) - 1
    if seed < 0 or last > SEED_MAX:
        span = "" if last == seed else f" (its {studies} studies use seeds up to {last})"
        raise StudyError(f"--seed {seed}{span}: expected an integer 0 … 2**63−1 "
                         f"({SEED_MAX})")
    if workers is not None and int(workers) < 0:
        raise StudyError(f"--workers {workers}: expected ≥ 1 (0 = all cores)")
    if scheduler and workers:
        raise StudyError("--workers applies to the local cluster; with --scheduler the "
                         "cluster's workers run the sessions")


def make_folder(out: Path, sub: str) -> Path:
    """``out/sub`` created (with ``out``; ``sub`` "" for ``out`` itself), or a StudyError naming
    ``--out``."""
    if out.exists() and not out.is_dir():
        raise StudyError(f"--out {out}: exists and is not a folder")
    try:
        (out / sub).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StudyError(f"--out {out}: cannot create {out / sub}: {exc.strerror}") from None
    return out / sub


#: The advisory lock a run holds on its folder (``--out``).
LOCK_FILE = ".myotact.lock"


@contextlib.contextmanager
def folder_lock(out: str | Path) -> Iterator[Path]:
    """Hold ``out/.myotact.lock`` while a run uses the folder (created if needed): a second run
    on the same folder is a :class:`StudyError` naming the process that holds it, instead of
    clearing the first run's sessions in progress. An advisory ``flock``, released when the
    process ends however it ends (``kill -9`` too); no lock where ``fcntl`` is missing, and a
    warning where the file system refuses locks."""
    out = make_folder(Path(out), "")
    try:
        f = open(out / LOCK_FILE, "a+")
    except OSError as exc:
        raise StudyError(f"--out {out}: cannot create {out / LOCK_FILE}: {exc.strerror}") from None
    try:
        try:
            import fcntl
        except ImportError:               # pragma: no cover - not POSIX
            fcntl = None
        if fcntl is not None:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                f.seek(0)
                who = f.read().strip() or "?"
                raise StudyError(f"--out {out}: in use by another run (process {who}); wait for "
                                 "it to end, or use another --out") from None
            except OSError as exc:        # a file system without locks (some NFS, FUSE, Lustre)
                warnings.warn(f"--out {out}: the file system cannot lock {LOCK_FILE} "
                              f"({exc.strerror}); a second run on this folder would not be "
                              "refused", RuntimeWarning, stacklevel=3)
            else:
                f.seek(0)
                f.truncate()
                f.write(f"{os.getpid()}\n")
                f.flush()
        yield out
    finally:
        f.close()                         # closing releases the lock


def plan_study(out_dir: str | Path, *, participants: int | None = None,
               trials: int | None = None, seed: int = 0,
               conditions: str | Sequence[str] = ("standard", "tactile"),
               config: Config | None = None, study: str = "",
               hold: contextlib.ExitStack | None = None) -> StudyPlan:
    """The sessions a study in ``out_dir`` still needs (resume), after checking the arguments
    and the sessions already there. Creates ``out_dir/sessions`` and clears its ``.tmp``;
    with ``hold`` (the run's ``ExitStack``) first takes :func:`folder_lock` on ``out_dir``
    into it."""
    cfg = config if config is not None else Config.default()
    sc = cfg.study
    conds = parse_conditions(conditions)
    n = sc.participants if participants is None else int(participants)
    n_trials = sc.trials if trials is None else int(trials)
    if n < len(conds) or n % len(conds):
        raise StudyError(f"--participants {n}: a balanced study of {len(conds)} group(s) "
                         f"needs a multiple of {len(conds)}" + (" ≥ 2" if len(conds) < 2 else ""))
    if n < 2:
        raise StudyError(f"--participants {n}: expected at least 2")
    check_run_args(trials=n_trials, seed=seed)
    out = Path(out_dir)
    sessions = make_folder(out, "sessions")
    if hold is not None:                  # the run's lock, before the resume clears .tmp
        hold.enter_context(folder_lock(out))
    failed = parse_failed_sensors(sc.failed_sensors)
    run_cfg = cfg.replace(study={"participants": n, "trials": n_trials})
    config_text = run_cfg.to_toml(comments=False)
    if conds != ("standard", "tactile"):
        config_text += f"\n# conditions = {','.join(conds)}\n"
    cohort = draw_cohort(n, seed, run_cfg)
    groups = assign_conditions(n, seed, conds)
    # sessions in progress of an interrupted run, and the old runner's temporary files
    shutil.rmtree(sessions / TMP_DIR, ignore_errors=True)
    for p in sessions.glob("*.part"):
        p.unlink()
    plan = StudyPlan(out, int(seed), n, n_trials, conds, run_cfg)
    for part, cond in zip(cohort, groups):
        path = sessions / f"{part.id}.h5"
        if path.exists() and _check_existing(path, part, cond, seed, n_trials, config_text):
            plan.done.append(path)
            continue
        plan.jobs.append(SessionJob(part.params, cond, run_cfg, int(seed), str(path), n_trials,
                                    failed.get(part.id, frozenset()), config_text, study))
    return plan


# -- the task ---------------------------------------------------------------------------------

def _progress_sender() -> Callable[[dict], None] | None:
    """Sends progress events to the client when running in a Dask worker, else None."""
    try:
        from distributed import get_worker
        worker = get_worker()
    except (ImportError, ValueError):
        return None
    return lambda msg: worker.log_event(PROGRESS_TOPIC, msg)


def session_task(job: SessionJob, token: str = "",
                 on_progress: Callable[[dict], None] | None = None) -> dict:
    """One participant's whole session (a Dask task; also runs in-process).

    Writes ``sessions/.tmp/<ID>-<random>.h5`` and renames it to ``sessions/<ID>.h5`` once
    finished. Progress events ``{"token", "participant", "study", "simulated_s", "trials_done",
    "trial_s"}`` go to :data:`PROGRESS_TOPIC` (in a worker) or ``on_progress``.
    """
    send = on_progress or _progress_sender()
    final = Path(job.path)
    tmp_dir = final.parent / TMP_DIR
    tmp_dir.mkdir(exist_ok=True)
    tmp = tmp_dir / f"{final.stem}-{uuid.uuid4().hex[:12]}.h5"
    state = {"trials_done": 0}

    def progress(simulated_s: float, trial_s: float | None) -> None:
        if trial_s is not None:
            state["trials_done"] += 1
        if send is not None:
            send({"token": token, "participant": job.participant, "study": job.study,
                  "simulated_s": float(simulated_s), "trials_done": state["trials_done"],
                  "trial_s": trial_s})

    progress(0.0, None)                        # started: the progress bar's speed counts
    s = run_session(Participant(job.params), job.condition, job.config, job.seed, tmp,
                    trials=job.trials,
                    failed=job.failed, study_config=job.config_text, on_progress=progress)
    os.replace(tmp, final)                     # the session appears only whole
    return {"participant": s.participant, "study": job.study, "path": str(final),
            "simulated_s": s.simulated_s, "steps": s.steps, "wall_s": s.wall_s,
            "versions": {"myotact": __version__, "mujoco": mujoco.__version__,
                         "numpy": np.__version__, "python": platform.python_version()}}


# -- the engine -------------------------------------------------------------------------------

@contextlib.contextmanager
def terminate_raises() -> Iterator[None]:
    """SIGTERM → :class:`StudyInterrupted` in the main thread while the block runs, so that a
    killed run closes the cluster it started instead of leaving workers behind."""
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


@contextlib.contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """SIGINT ignored while the local workers are spawned: they inherit it, so a Ctrl-C (sent
    to the whole process group) reaches only this process, which closes the cluster, instead
    of each worker dying with a traceback of its own."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


#: The local cluster's background work, slowed to what sessions of minutes need: no dashboard,
#: so no statistical profiler (a stack sampler every 10 ms); the event-loop watchdog every 1 s
#: (20 ms), the memory monitors every 1 s (100 ms), the system monitor every 5 s (500 ms).
#: Measured, an idle 1-worker cluster over 60 s: 7.3 CPU s (scheduler 2.8, nanny 2.8, worker
#: 1.6) with distributed's defaults, 1.1 CPU s with these (docs/power.md "Speed").
QUIET_CLUSTER = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}


@contextlib.contextmanager
def session_client(workers: int | None = 0, scheduler: str | None = None) -> Iterator[Any]:
    """What :func:`run_jobs` runs the sessions on: :func:`dask_client`'s client, or None — the
    sessions one after another in this process — for one local worker (``workers`` 1, or 0 on
    a 1-core machine): a cluster of one worker would add only its start, its background work
    and the results' transfer (``benchmarks/bench_dask.py``)."""
    if not scheduler and (int(workers) if workers else default_workers()) == 1:
        yield None
        return
    with dask_client(workers, scheduler) as client:
        yield client


@contextlib.contextmanager
def dask_client(workers: int | None = 0, scheduler: str | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: of ``scheduler`` (``tcp://HOST:PORT``, an existing cluster), or
    of a ``LocalCluster`` of ``workers`` single-threaded worker processes (0/None: one per core)
    that is closed when the block ends, however it ends. Local workers exit by themselves if
    this process dies (distributed's parent-alive pipe)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise StudyError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = default_workers() if not workers else int(workers)
    if n < 1:
        raise StudyError(f"--workers {n}: expected ≥ 1 (0 = all cores)")
    with warnings.catch_warnings(), _workers_ignore_sigint(), dask.config.set(QUIET_CLUSTER):
        warnings.simplefilter("ignore")        # distributed's notes on ports and dashboards
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.CRITICAL,
                               scheduler_port=0)
        # (CRITICAL: a worker's heartbeat that meets the scheduler closing at Ctrl-C logs an
        # ERROR with a traceback; a task's own error reaches the client and is raised there)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


class LongestFirst:
    """The order in which :func:`run_jobs` submits sessions to a cluster: the longest expected
    first (list scheduling's LPT rule), so that the study does not end with one long session
    running alone while the other workers idle. A session's expected length is the mean
    simulated time of the finished sessions of its condition (in this run); a condition with
    none finished yet counts as the longest, the one with the fewest sessions started first (so
    every condition is measured early); ties go in the plan's order. Which session runs when
    changes no result (each draws only from its participant's seed)."""

    def __init__(self, jobs: Sequence[SessionJob]):
        self.jobs = list(jobs)
        self.queue = list(range(len(self.jobs)))
        self.started: dict[str, int] = {}
        self.done: dict[str, list[float]] = {}

    @property
    def left(self) -> int:
        return len(self.queue)

    def expected_s(self, condition: str) -> float:
        d = self.done.get(condition)
        return sum(d) / len(d) if d else math.inf

    def take(self) -> int:
        """The next job's index (removed from the queue)."""
        def key(i: int):
            c = self.jobs[i].condition
            return (-self.expected_s(c), self.started.get(c, 0), i)
        i = min(self.queue, key=key)
        self.queue.remove(i)
        c = self.jobs[i].condition
        self.started[c] = self.started.get(c, 0) + 1
        return i

    def finished(self, i: int, result: dict) -> None:
        c = self.jobs[i].condition
        self.done.setdefault(c, []).append(float(result.get("simulated_s", 0.0)))


def run_jobs(jobs: Sequence[SessionJob], client: Any = None, *,
             on_event: Callable[[dict], None] | None = None,
             on_result: Callable[[dict], None] | None = None,
             tick: Callable[[], None] | None = None, poll_s: float = 0.25) -> list[dict]:
    """Run ``jobs`` on the Dask ``client`` (None: one after another in this process); returns
    the results of :func:`session_task` in the order of ``jobs``.

    ``on_event(msg)``: each progress event (any thread); ``on_result(result)``: each finished
    session (this thread); ``tick()``: every ``poll_s`` while waiting (in this process: at each
    progress event, after the calibration and after every trial). A task whose worker dies
    is re-run by Dask on another worker; a task that raises stops the run (the error is raised
    here after the other tasks are cancelled).
    """
    token = uuid.uuid4().hex[:12]
    if client is None:
        def progress(msg: dict) -> None:   # in this process: the bar redrawn at each report
            if on_event is not None:
                on_event(msg)
            if tick is not None:
                tick()
        out = []
        for job in jobs:
            res = session_task(job, token, on_progress=progress)
            if on_result is not None:
                on_result(res)
            out.append(res)
            if tick is not None:
                tick()
        return out
    handler = None
    if on_event is not None:
        def handler(event):
            msg = event[1] if isinstance(event, tuple) else event
            if isinstance(msg, dict) and msg.get("token") == token:
                on_event(msg)
        client.subscribe_topic(PROGRESS_TOPIC, handler)
    from distributed import wait

    order = LongestFirst(jobs)
    results: list[dict | None] = [None] * len(jobs)
    pending: dict[int, Any] = {}
    slots, asked = 1, -math.inf
    try:
        while pending or order.left:
            # half as many sessions again in flight as the cluster has threads, at least one
            # more (threads asked at most every 2 s): a freed worker starts at once, even while
            # on_result finishes a study here, and an adaptive cluster sees work to scale to;
            # each the longest expected when submitted (a deeper queue decides earlier)
            if order.left and time.monotonic() - asked > 2.0:
                slots, asked = max(1, sum(client.nthreads().values())), time.monotonic()
            while order.left and len(pending) < slots + max(1, slots // 2):
                i = order.take()
                job = jobs[i]
                pending[i] = client.submit(
                    session_task, job, token, pure=False,
                    key=f"myotact-session-{job.study or 'study'}-{job.participant}-{token}")
            for i in [i for i, f in pending.items() if f.done()]:
                res = pending.pop(i).result()     # re-raises the task's error
                results[i] = res
                order.finished(i, res)
                if on_result is not None:
                    on_result(res)
            if tick is not None:
                tick()
            if pending:
                with contextlib.suppress(TimeoutError):
                    wait(list(pending.values()), timeout=poll_s, return_when="FIRST_COMPLETED")
    finally:
        if pending:
            client.cancel(list(pending.values()))
        if handler is not None:
            with contextlib.suppress(Exception):
                client.unsubscribe_topic(PROGRESS_TOPIC)
    return [r for r in results if r is not None]
