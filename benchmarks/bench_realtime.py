"""Real-time loop over loopback LSL: late ticks and input-to-command latency (SYSTEM.md §10).

    python benchmarks/bench_realtime.py [--duration 60] [--baseline-s 10]

Three processes: ``myotact run`` (the runtime, raw sEMG through the envelope, standard condition,
recording the session), and a SEPARATE loopback process (``python -m myotact.runtime.loopback``)
that publishes sEMG, pressure and contact at 1 kHz and receives the motor stream in a thread that
blocks in liblsl. Latency of an input sample = arrival, in the loopback process, of the first motor sample
whose timestamp (= the LSL timestamp of the newest input sample the command answers) is at
least that sample's push time − that push time: sample-in → command-out, measured outside the
runtime, round trip of LSL included. Late ticks come from the runtime's per-tick record (``/runtime/000``): a tick is late
by more than 1 ms when it woke more than 1 ms after it opened, answered more than 1 ms after its
period closed, or was skipped.

Baseline in the same run: an echo process (block on the sEMG inlet, push a motor sample with its
timestamp at once — no controller, no loop) driven by the same loopback source for
``--baseline-s``: the latency that LSL and the machine alone give.

Prints the machine (CPU, cores, load average) since the machine may be shared.
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np

TREE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TREE / "src"))

from myotact.config import Config  # noqa: E402

KEYS = ("emg", "pressure", "contact", "motor", "tactor", "markers", "commands")


def _config(tmp: Path, tag: str, **extra) -> Path:
    lsl = {k: {"name": f"{tag}.{k}", "source_id": f"{tag}-{k}"} for k in KEYS}
    extra.setdefault("runtime", {"auto_trial": True})
    cfg = Config.default().replace(lsl={**lsl, "resolve_timeout_s": 30.0}, **extra)
    path = tmp / f"{tag}.toml"
    path.write_text(cfg.to_toml(), encoding="utf-8")
    return path


def _signals(path: Path, seconds: float, seed: int = 0) -> Path:
    n = int(round(seconds * 1000))
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1000.0
    act = 0.5 + 0.5 * np.sin(2 * np.pi * 0.25 * t)             # slow flexion / extension
    emg = np.column_stack([0.3 * act, 0.3 * (1 - act)]) * rng.standard_normal((n, 2))
    np.savez(path, emg=emg, pressure=0.5 + 0.2 * np.sin(2 * np.pi * 0.5 * t),
             contact=np.where(np.sin(2 * np.pi * 0.2 * t) > 0, 1.5, 0.0))
    return path


def _echo(config_path: str, seconds: float) -> None:
    """The baseline: answer every sEMG sample at once with a motor sample of its timestamp."""
    from myotact.devices.lsl import (INPUT_STREAMS, OUTPUT_STREAMS, import_pylsl, make_outlet,
                                     resolve_streams)
    cfg = Config.load(config_path)
    pylsl = import_pylsl(cfg.lsl)
    info = resolve_streams(pylsl, {"emg": (cfg.lsl.emg, INPUT_STREAMS["emg"])}, 30.0)["emg"]
    outs = {k: make_outlet(pylsl, getattr(cfg.lsl, k), OUTPUT_STREAMS[k])
            for k in OUTPUT_STREAMS}
    inlet = pylsl.StreamInlet(info, max_buflen=2, max_chunklen=1)
    inlet.open_stream(10.0)
    buf = np.zeros((256, 2))
    end = time.monotonic() + seconds
    outs["motor"].push_sample([0.0, 0.0, 0.0])
    while time.monotonic() < end:
        _, ts = inlet.pull_chunk(timeout=0.05, max_samples=256, dest_obj=buf, min_samples=1,
                                 as_numpy=True)
        if len(ts):
            outs["motor"].push_sample([0.0, 0.0, 0.0], float(ts[-1]))


def _machine() -> str:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()
    import pylsl
    return (f"{platform.node()}: {cpu}, {os.cpu_count()} cores, {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, pylsl "
            f"{pylsl.__version__} (liblsl {pylsl.library_version()}), load average "
            f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def _latency(out: np.lib.npyio.NpzFile) -> np.ndarray:
    """Per input sample: arrival of the first command answering it (motor timestamp ≥ its
    timestamp) − its push time. Repeated motor samples (a tick with no new input, or zeros while
    the watchdog holds) do not count as answers; an input merged into a later tick is answered
    by that tick's command."""
    ts, arr = out["motor_ts"], out["motor_arrival"]
    in_ts = out["in_ts"]
    j = np.searchsorted(ts, in_ts, side="left")
    answered = j < ts.size
    return arr[j[answered]] - in_ts[answered]


def _pct(a: np.ndarray) -> str:
    p50, p99, p999 = np.percentile(a, [50, 99, 99.9]) * 1e3
    return (f"p50 {p50:.3f} ms, p99 {p99:.3f} ms, p99.9 {p999:.3f} ms, max {a.max() * 1e3:.2f} ms "
            f"(n = {a.size})")


def _spawn(*args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(TREE / "src")}
    return subprocess.Popen([sys.executable, *args], env=env, cwd=str(TREE),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait(*procs: subprocess.Popen, timeout: float) -> None:
    for p in procs:
        try:
            _, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            _, err = p.communicate()
        if p.returncode != 0:
            raise SystemExit(f"{p.args} exited {p.returncode}:\n{err[-3000:]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=60.0, help="scripted seconds at 1 kHz")
    ap.add_argument("--baseline-s", type=float, default=10.0, help="echo baseline seconds (0: off)")
    ap.add_argument("--realtime", action="store_true",
                    help="run the runtime ([runtime] realtime_priority) and the loopback process "
                         "with SCHED_FIFO priority")
    ap.add_argument("--echo", nargs=2, metavar=("CONFIG", "SECONDS"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.echo:
        if args.realtime:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
        _echo(args.echo[0], float(args.echo[1]))
        return
    print("machine:", _machine())
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        tag = "bench" + uuid.uuid4().hex[:8]
        cfg = _config(tmp, tag, runtime={"auto_trial": True,
                                         "realtime_priority": bool(args.realtime)})
        rt = ("--realtime",) if args.realtime else ()
        print("priority:", "SCHED_FIFO 50 (runtime and loopback)" if args.realtime else
              "normal (SCHED_OTHER)")
        sig = _signals(tmp / "in.npz", args.duration)
        rec, out = tmp / "run.h5", tmp / "out.npz"
        t0 = time.monotonic()
        run = _spawn("-m", "myotact", "run", "--config", str(cfg), "--duration",
                     f"{args.duration + 3.0:.1f}", "--record", str(rec), "--log-level", "warning")
        src = _spawn("-m", "myotact.runtime.loopback", "--config", str(cfg), "--signals",
                     str(sig), "--out", str(out), *rt)
        _wait(src, run, timeout=args.duration + 120)
        wall = time.monotonic() - t0
        o = np.load(out)
        lat = _latency(o)
        import h5py
        with h5py.File(rec, "r") as f:
            g = f["runtime"]["000"]
            lsl_time = g["lsl_time"][()]
            wake, answer = g["wake_late_s"][()], g["answer_s"][()]
            t = f["trials"]["000"]["t"][()]
        in_ts = o["in_ts"]
        # the ticks from the one answering the first scripted sample to the one answering the
        # last (after that the runtime only holds the motor at zero: the source has stopped)
        first = int(np.searchsorted(lsl_time, in_ts[0], side="left"))
        last = int(np.searchsorted(lsl_time, in_ts[-1], side="left"))
        keep = np.zeros(lsl_time.size, bool)
        keep[first:last + 1] = True
        idx = np.flatnonzero(keep)
        gaps = np.diff(t[idx[0]:idx[-1] + 1])
        missed = int(np.sum(np.maximum(0, np.round(gaps / 0.001) - 1)))
        late = int(np.sum((wake[keep] > 0.001) | (answer[keep] - 0.001 > 0.001)))
        ticks = int(keep.sum()) + missed
        print(f"runtime: {ticks} ticks over the {args.duration:g} s script, late by > 1 ms: "
              f"{late + missed} ({100 * (late + missed) / ticks:.3f} %; {missed} skipped), "
              f"target < 0.1 %")
        print(f"runtime: input-to-command latency measured by the separate process: {_pct(lat)}; "
              "target p99 ≤ 2 ms")
        print(f"runtime: command sent after D_k: p50 {np.median(answer[keep]) * 1e3:.3f} ms; "
              f"wall {wall:.1f} s")
        # who stalled: the longest pause between two pushes of the source, and between two
        # executed ticks of the runtime (a pause in both at once = the whole VM was descheduled)
        src_gap = np.diff(in_ts)
        g_src = int(np.argmax(src_gap))
        tick_gap = np.diff(t[idx[0]:idx[-1] + 1])
        g_rt = int(np.argmax(tick_gap))
        t_rt = lsl_time[idx[0] + g_rt] - in_ts[0]
        print(f"longest pause: source {src_gap[g_src] * 1e3:.1f} ms at {in_ts[g_src] - in_ts[0]:.2f} s"
              f" of the script; runtime {tick_gap[g_rt] * 1e3:.1f} ms at {t_rt:.2f} s; source "
              f"pushes > 5 ms apart: {int(np.sum(src_gap > 0.005))}, runtime ticks > 5 ms apart: "
              f"{int(np.sum(tick_gap > 0.005))}")
        if args.baseline_s > 0:
            cfg_b = _config(tmp, tag + "b")
            sig_b = _signals(tmp / "in_b.npz", args.baseline_s, seed=1)
            echo = _spawn(str(Path(__file__).resolve()), "--echo", str(cfg_b),
                          f"{args.baseline_s + 3:.1f}", *rt)
            src_b = _spawn("-m", "myotact.runtime.loopback", "--config", str(cfg_b), "--signals",
                           str(sig_b), "--out", str(tmp / "out_b.npz"), *rt)
            _wait(src_b, echo, timeout=args.baseline_s + 120)
            lat_b = _latency(np.load(tmp / "out_b.npz"))
            print(f"baseline echo (LSL round trip, no controller): {_pct(lat_b)}")
            print(f"ratio runtime / echo latency: p50 {np.median(lat) / np.median(lat_b):.2f}, "
                  f"p99 {np.percentile(lat, 99) / np.percentile(lat_b, 99):.2f}")
    print("machine after:", _machine().split("load average")[1].strip())


if __name__ == "__main__":
    main()
