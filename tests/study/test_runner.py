"""The study runner end to end on a tiny study: deterministic for any worker count, resumable
after a kill with the same results, CLI errors. Needs the bench and the participants."""
import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from myotact.cli.study import study as study_cmd
from myotact.config import Config

#: whole studies in worker processes: outside the fast loop (-m "not slow and not integration")
pytestmark = pytest.mark.integration

try:
    from myotact.bench import Bench  # noqa: F401
    from myotact.participants import draw_cohort  # noqa: F401
    from myotact.study.trial import run_trial  # noqa: F401
    READY = True
except ImportError:
    READY = False
needs_sim = pytest.mark.skipif(not READY, reason="bench/participants/run_trial not in this build")

SRC = str(Path(__file__).resolve().parents[2] / "src")
# A tiny study: 3 s trials, no practice (the protocol's phases are tested by their keys).
TINY = {"limit_s": 3.0, "practice_vision_successes": 0, "practice_blind_s": 0.0}


def tiny_config(tmp_path):
    cfg = Config.default().replace(study=TINY, calibration={"window_s": 2.0})
    path = tmp_path / "tiny.toml"
    path.write_text(cfg.to_toml())
    return cfg, path


def files(d):
    return {n: (d / n).read_text() for n in ("trials.csv", "participants.csv")}


@needs_sim
def test_worker_count_does_not_change_results(tmp_path):
    from myotact.pipelines.study import run_study
    cfg, _ = tiny_config(tmp_path)
    a = run_study(tmp_path / "a", participants=2, trials=2, seed=3, config=cfg,
                  progress=False, permutations=0, report=False, engine="inline")
    import io

    from rich.console import Console
    log = io.StringIO()
    b = run_study(tmp_path / "b", participants=2, trials=2, seed=3, workers=2, config=cfg,
                  progress=True, console=Console(file=log, width=100), permutations=0,
                  report=False)
    lines = log.getvalue().splitlines()                        # plain lines in a log file
    assert lines[-1].startswith("sessions 2/2 done") and "elapsed" in lines[-1]
    assert files(tmp_path / "a") == files(tmp_path / "b")
    assert a["steps"] == b["steps"] > 0 and a["simulated_s"] == b["simulated_s"]
    assert a["simulated_s"] > a["steps"] * 1e-3            # calibration counts too
    for k in ("software_version", "seed", "participants", "trials", "workers", "wall_s"):
        assert k in a
    assert b["workers"] == 2 and a["workers"] == 1
    import mujoco
    import numpy
    assert b["versions"]["mujoco"] == mujoco.__version__
    assert b["versions"]["numpy"] == numpy.__version__
    assert set(b["versions"]) == {"myotact", "mujoco", "numpy", "python"}
    assert not (tmp_path / "b" / "sessions" / ".tmp").exists()


@needs_sim
def test_resuming_a_finished_study_keeps_its_wall_time(tmp_path):
    import json

    from myotact.pipelines.study import run_study
    cfg, _ = tiny_config(tmp_path)
    first = run_study(tmp_path / "s", participants=2, trials=1, seed=2, config=cfg,
                      progress=False, permutations=0, report=False, engine="inline")
    again = run_study(tmp_path / "s", participants=2, trials=1, seed=2, workers=2, config=cfg,
                      progress=False, permutations=0, report=False)
    assert again["wall_s"] == first["wall_s"] and again["workers"] == first["workers"] == 1
    assert json.loads((tmp_path / "s" / "run.json").read_text())["wall_s"] == first["wall_s"]


def test_an_orphaned_writer_cannot_recreate_a_removed_session(tmp_path):
    """The resume removes a session in progress; the writer that still holds it (a worker of a
    killed run) fails on its next trial instead of creating an empty file (opened r+, not a)."""
    import numpy as np

    from myotact.study.recording import SessionFileError, SessionWriter
    path = tmp_path / "P01.h5"
    w = SessionWriter(path, "P01", "standard", 1, Config.default())
    t = np.arange(10) * 1e-3
    attrs = {"score": 0.0, "time_remaining": 0.0, "completed": False, "duration_s": 0.01}
    w.write_trial(1, attrs, {"pressure": np.zeros(10)}, t)
    path.unlink()
    with pytest.raises(SessionFileError, match="P01.h5"):
        w.write_trial(2, attrs, {"pressure": np.zeros(10)}, t)
    with pytest.raises(SessionFileError):
        w.finish(steps=1)
    assert not path.exists()


def test_conditions_are_checked():
    from myotact.study.runner import StudyError, parse_conditions
    assert parse_conditions("standard,tactile") == ("standard", "tactile")
    assert parse_conditions("tactile") == ("tactile",)
    assert parse_conditions("standard,feedback,reflexes,tactile") == (
        "standard", "feedback", "reflexes", "tactile")
    with pytest.raises(StudyError, match="'haptic' is not a condition"):
        parse_conditions("standard,haptic")
    with pytest.raises(StudyError, match="distinct"):
        parse_conditions("standard,standard")
    res = CliRunner().invoke(study_cmd, ["--conditions", "reflexes,haptic", "--quiet"])
    assert res.exit_code != 0 and "haptic" in res.output and "Traceback" not in res.output


@needs_sim
def test_the_cohort_is_the_same_whatever_the_conditions():
    """The people of a seed do not depend on the conditions; the protocol assigns them in
    balanced groups (the default study's groups are a permutation of its seed)."""
    from myotact.participants import draw_cohort
    from myotact.study.runner import assign_conditions
    a = draw_cohort(8, 3, Config.default())
    b = draw_cohort(8, 3, Config.default())
    assert [p.params for p in a] == [p.params for p in b]
    g = assign_conditions(8, 3, ("standard", "tactile"))
    assert sorted(g) == ["standard"] * 4 + ["tactile"] * 4
    assert g == assign_conditions(8, 3, ("standard", "tactile"))
    four = assign_conditions(8, 3, ("standard", "feedback", "reflexes", "tactile"))
    assert all(four.count(c) == 2 for c in set(four))
    assert assign_conditions(4, 3, ("tactile",)) == ("tactile",) * 4


def test_time_left_counts_practice_and_is_never_zero_while_work_remains():
    from myotact.study.progress import SessionProgress
    cfg = Config.default()
    now = [100.0]
    prog = SessionProgress(total=4, done=0, trials=20, workers=2, config=cfg, enabled=False,
                           clock=lambda: now[0])
    assert prog.left_s() is None                       # nothing measured yet
    now[0] = 160.0                                     # a minute of cluster start: not counted
    for pid in ("P01", "P02"):
        prog.on_event({"participant": pid, "simulated_s": 0.0, "trials_done": 0})
    now[0] = 170.0                                     # 10 s later, both calibrated + practice
    for pid in ("P01", "P02"):
        prog.on_event({"participant": pid, "simulated_s": 200.0, "trials_done": 0})
    # 20 simulated s per worker second; each session needs ≈ 319 s before its trials + 20 × 60
    whole = 3 * cfg.calibration.window_s + 4 + 300 + 20 * cfg.study.limit_s
    assert prog.left_s() == pytest.approx((4 * whole - 400) / (20.0 * 2), rel=1e-9)
    prog.on_event({"participant": "P01", "simulated_s": 340.0, "trials_done": 1,
                   "trial_s": 40.0})
    now[0] = 200.0
    prog.on_result({"participant": "P01", "simulated_s": 1100.0})
    prog.on_result({"participant": "P02", "simulated_s": 1100.0})
    prog.on_result({"participant": "P03", "simulated_s": 1100.0})
    assert prog.left_s() >= 1.0                        # one session left: never 0:00:00
    prog.on_result({"participant": "P04", "simulated_s": 1100.0})
    assert prog.left_s() == 0.0


@needs_sim
@pytest.mark.integration
def test_interrupted_study_resumes_with_the_same_results(tmp_path):
    from myotact.study.recording import SessionReader
    cfg, cfg_path = tiny_config(tmp_path)
    args = ["--participants", "2", "--trials", "2", "--seed", "4", "--workers", "1",
            "--config", str(cfg_path), "--quiet", "--no-report"]
    ref = CliRunner().invoke(study_cmd, ["--out", str(tmp_path / "ref"), *args])
    assert ref.exit_code == 0, ref.output
    out = tmp_path / "cut"
    env = dict(os.environ, PYTHONPATH=SRC)
    proc = subprocess.Popen([sys.executable, "-m", "myotact", "study", "--out", str(out), *args],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = out / "sessions" / "P01.h5"
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            if first.exists():
                try:
                    if SessionReader(first).finished:
                        break
                except OSError:
                    pass
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert SessionReader(first).finished
    assert not (out / "trials.csv").exists()              # killed before the tables
    created = SessionReader(first).meta["created"]
    res = CliRunner().invoke(study_cmd, ["--out", str(out), *args])
    assert res.exit_code == 0, res.output
    assert SessionReader(first).meta["created"] == created  # the finished session was kept
    assert files(out) == files(tmp_path / "ref")
    # a different seed in the same folder is refused, naming the file
    bad = CliRunner().invoke(study_cmd, ["--out", str(out), *args[:4], "--seed", "5",
                                         *args[6:]])
    assert bad.exit_code != 0 and "P01.h5" in bad.output


def _stat(d):
    """(state, parent pid) of the process whose /proc directory is ``d``, or None."""
    try:
        stat = (d / "stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2:].split()
    return fields[0], int(fields[1])


def _children(pid):
    """Pids of the live processes whose parent is ``pid`` (Linux /proc)."""
    return [int(d.name) for d in Path("/proc").iterdir() if d.name.isdigit()
            and (st := _stat(d)) is not None and st[1] == pid and st[0] != "Z"]


def _alive(pid):
    st = _stat(Path(f"/proc/{pid}"))
    return st is not None and st[0] != "Z"


@needs_sim
@pytest.mark.integration
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_sigterm_stops_the_workers(tmp_path):
    """SIGTERM to `myotact study` stops its worker processes too (none is left running into
    the folder), says how to resume, and exits non-zero; the resumed run completes."""
    cfg, cfg_path = tiny_config(tmp_path)
    out = tmp_path / "s"
    args = ["--out", str(out), "--participants", "2", "--trials", "3", "--seed", "6",
            "--workers", "2", "--config", str(cfg_path), "--quiet", "--no-report"]
    env = dict(os.environ, PYTHONPATH=SRC)
    proc = subprocess.Popen([sys.executable, "-m", "myotact", "study", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait_for(out, "*.h5"), "no session started within 120 s"
        kids = _descendants(proc.pid)
        assert len(kids) >= 2                     # the two Dask worker processes
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0
    assert "resumes" in err
    assert _wait_gone(kids), "worker processes outlived the study"
    res = CliRunner().invoke(study_cmd, args)
    assert res.exit_code == 0, res.output
    assert (out / "participants.csv").exists()


def _descendants(pid):
    kids = _children(pid)
    return kids + [d for k in kids for d in _descendants(k)]


def _wait_for(out, pattern, timeout_s=120.0):
    """Wait until a session file matching ``pattern`` (under ``out/sessions``) exists."""
    deadline = time.time() + timeout_s
    while time.time() < deadline and not list((out / "sessions").glob(pattern)):
        time.sleep(0.05)                          # the workers are writing their sessions
    return bool(list((out / "sessions").glob(pattern)))


def _wait_gone(kids, within_s=10.0):
    deadline = time.time() + within_s
    while time.time() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.05)
    return not any(_alive(k) for k in kids)


@needs_sim
@pytest.mark.integration
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_kill9_of_the_study_leaves_no_process(tmp_path):
    """kill -9 of `myotact study` (no handler can run): its Dask workers exit by themselves
    within a few seconds, and the resumed run completes."""
    cfg, cfg_path = tiny_config(tmp_path)
    out = tmp_path / "k"
    args = ["--out", str(out), "--participants", "2", "--trials", "3", "--seed", "8",
            "--workers", "2", "--config", str(cfg_path), "--quiet", "--no-report"]
    env = dict(os.environ, PYTHONPATH=SRC)
    proc = subprocess.Popen([sys.executable, "-m", "myotact", "study", *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(out, ".tmp/*.h5")
        kids = _descendants(proc.pid)
        assert len(kids) >= 2, kids               # at least the two worker processes
        proc.kill()
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert _wait_gone(kids), "processes outlived the killed study"
    res = CliRunner().invoke(study_cmd, args)
    assert res.exit_code == 0, res.output
    assert (out / "participants.csv").exists() and not (out / "sessions" / ".tmp").exists()


@needs_sim
@pytest.mark.integration
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_ctrl_c_closes_the_cluster(tmp_path):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) closes the local
    cluster: exit status 130, a line on how to resume, no process left."""
    _, cfg_path = tiny_config(tmp_path)
    out = tmp_path / "c"
    env = dict(os.environ, PYTHONPATH=SRC)
    proc = subprocess.Popen([sys.executable, "-m", "myotact", "study", "--out", str(out),
                             "--participants", "2", "--trials", "3", "--workers", "2",
                             "--config", str(cfg_path), "--no-report"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _wait_for(out, ".tmp/*.h5")
        kids = _descendants(proc.pid)
        assert len(kids) >= 2, kids
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and "resumes" in err and "Traceback" not in err
    assert _wait_gone(kids), "processes outlived the interrupted study"


def test_cli_rejects_an_odd_cohort(tmp_path):
    res = CliRunner().invoke(study_cmd, ["--out", str(tmp_path / "x"), "--participants", "3",
                                         "--quiet"])
    assert res.exit_code != 0
    assert "--participants 3" in res.output and "multiple of 2" in res.output


@needs_sim
def test_session_protocol_phases_and_failed_sensors(tmp_path):
    """Calibration, both practice phases (cut at their time limits) and the recorded trials;
    an injected pressure failure reads 0 V on the bench and its metric is missing."""
    import math

    from myotact.participants import Participant, draw_cohort
    from myotact.study.metrics import session_metrics
    from myotact.study.protocol import run_session
    from myotact.study.recording import SessionReader
    cfg = Config.default().replace(study={**TINY, "practice_vision_successes": 1,
                                          "practice_vision_max_s": 1.5,
                                          "practice_blind_s": 2.5},
                               calibration={"window_s": 2.0})
    part = Participant(draw_cohort(2, 0, cfg)[0].params)
    s = run_session(part, "standard", cfg, 0, tmp_path / "P01.h5", trials=2,
                    failed=frozenset({"pressure"}))
    r = SessionReader(tmp_path / "P01.h5")
    assert r.finished and r.trials() == [1, 2] and r.failed_sensors == {"pressure"}
    # practice: one trial cut at 1.5 s with vision (no success is possible so fast), one of
    # 2.5 s without vision; then the two recorded trials of at most 3 s
    assert s.practice_trials == 2
    assert 1500 + 2500 + 2 <= s.steps <= 1500 + 2500 + 2 * 3000
    assert s.simulated_s > s.steps * 1e-3                   # + calibration windows
    for i in r.trials():
        _, arr = r.trial(i)
        assert (arr["pressure"] == 0.0).all()               # the dead sensor
    assert all(math.isnan(m["fast_slip_rate"]) for m in session_metrics(r))
    assert r.meta["model_xml"].lstrip().startswith("<")


def test_one_local_worker_runs_the_sessions_in_this_process(monkeypatch):
    """``workers`` 1 (or 0 on a 1-core machine) starts no cluster: run_jobs gets None."""
    from myotact.study import runner
    with runner.session_client(1) as client:
        assert client is None
    monkeypatch.setattr(runner, "default_workers", lambda: 1)
    with runner.session_client(0) as client:
        assert client is None
    started = []

    @contextlib.contextmanager
    def cluster(workers, scheduler):        # what a cluster is asked for (none is started)
        started.append((workers, scheduler))
        yield "client"
    monkeypatch.setattr(runner, "dask_client", cluster)
    with runner.session_client(1, "tcp://127.0.0.1:1") as client:
        assert client == "client"
    with runner.session_client(2) as client:
        assert client == "client"
    assert started == [(1, "tcp://127.0.0.1:1"), (2, None)]


def test_sessions_are_submitted_longest_expected_first():
    """LongestFirst: every condition is started before any is known, then the condition whose
    finished sessions were longest goes first; ties in the plan's order."""
    from types import SimpleNamespace
    from myotact.study.runner import LongestFirst
    jobs = [SimpleNamespace(condition=c) for c in ("standard", "standard", "tactile",
                                                   "tactile", "standard", "tactile")]
    order = LongestFirst(jobs)
    assert [order.take(), order.take()] == [0, 2]       # one of each condition first
    order.finished(2, {"simulated_s": 900.0})           # tactile known; standard still not
    assert order.take() == 1
    order.finished(0, {"simulated_s": 1300.0})          # standard the longer
    assert order.take() == 4
    order.finished(1, {"simulated_s": 1100.0})          # standard's mean 1200 s > 900 s
    assert order.expected_s("standard") == 1200.0
    assert [order.take(), order.take()] == [3, 5] and order.left == 0


def test_a_second_run_on_a_folder_in_use_is_refused(tmp_path):
    """folder_lock: while a run holds the folder, another (here a second lock of this process,
    another open file) is a StudyError naming the process; released when the run ends."""
    from myotact.study.runner import LOCK_FILE, StudyError, folder_lock
    out = tmp_path / "s"
    with folder_lock(out):
        assert (out / LOCK_FILE).read_text().strip() == str(os.getpid())
        with pytest.raises(StudyError, match=rf"in use by another run \(process {os.getpid()}\)"):
            with folder_lock(out):
                pass
        res = CliRunner().invoke(study_cmd, ["--out", str(out), "--participants", "2",
                                             "--trials", "1", "--quiet"])
        assert res.exit_code != 0 and "in use by another run" in res.output, res.output
        assert not (out / "sessions").exists() or not any((out / "sessions").iterdir())
    with folder_lock(out):                              # released: taken again
        pass
    (tmp_path / "f").write_text("")
    with pytest.raises(StudyError, match="not a folder"):
        with folder_lock(tmp_path / "f"):
            pass


@needs_sim
def test_in_this_process_the_progress_is_ticked_at_every_report(tmp_path):
    """run_jobs without a cluster: tick() at each progress event (calibration, every practice
    and recorded trial), so that the bar and its time left move during a session."""
    from myotact.study.runner import plan_study, run_jobs
    cfg, _ = tiny_config(tmp_path)
    plan = plan_study(tmp_path / "s", participants=2, trials=2, seed=3, config=cfg)
    events, ticks = [], []
    run_jobs(plan.jobs[:1], None, on_event=events.append, tick=lambda: ticks.append(1))
    assert len(events) >= 3 and len(ticks) == len(events) + 1     # and once after the session


def test_a_file_system_without_locks_warns_and_runs(tmp_path, monkeypatch):
    import errno
    import fcntl
    from myotact.study.runner import folder_lock

    def refuse(*a):
        raise OSError(errno.ENOLCK, "No locks available")
    monkeypatch.setattr(fcntl, "flock", refuse)
    with pytest.warns(RuntimeWarning, match="cannot lock .*No locks available"):
        with folder_lock(tmp_path / "s"):
            pass
