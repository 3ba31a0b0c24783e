"""What if slip detection were armed only by a grasp *held* for H ms? (not the product's rule)

    PYTHONPATH=src python benchmarks/fast_slip_arming_whatif.py STUDY_DIR [STUDY_DIR ...]

SYSTEM.md §9 arms the detector in the first tick with ``pressure ≥ p_grasp_v``; a spike of a
few ms (the thumb pad striking the object) therefore arms it. This script re-runs the
detector's own core (:class:`myotact.control.reflex.SlipCore`, the candidate functions and
the pressure filter of ``myotact.control``) on a study's recordings with the arming input
replaced by "p ≥ p_g for the last H ticks", and prints the fast-slip rate per group (mean of
the participants' means, as the metric) for H = 1 (the product's rule), 10, 20 and 50 ms.
It informs a specification decision; the product and its metric are unchanged.
"""
import sys
from pathlib import Path

import numpy as np

from myotact.config import Config
from myotact.control import reflex as R
from myotact.study.recording import SessionReader

HOLDS_MS = (1, 10, 20, 50)


def fast_slips(p: np.ndarray, u_open: np.ndarray, cfg: Config, hold: int) -> int:
    rc, dt, n = cfg.reflex, 0.001, p.size
    grasp = p >= rc.p_grasp_v
    if hold > 1:
        grasp = np.convolve(grasp.astype(int), np.ones(hold, int))[:n] >= hold
    opening = np.nan_to_num(np.asarray(u_open, float)) > 0
    pf = R.PressureFilter(cfg.pressure, 1.0 / dt).process(p)
    fast = np.zeros(n, bool)
    fast[1:] = R.fast_candidate(pf[1:] - pf[:-1], dt, rc.q_fast_v_per_s)
    w = R.ticks(rc.slow_window_s, dt)
    slow = np.zeros(n, bool)
    slow[w:] = R.slow_candidate(pf[w:] - pf[:-w], rc.p_slow_v)
    cand = fast | slow
    cand[0] = False
    ev = np.where(opening, 0, np.where(grasp, 1, -1))
    idx = np.flatnonzero(ev >= 0)
    keep = np.ones(idx.size, bool)
    keep[1:] = ev[idx][1:] != ev[idx][:-1]
    change = np.zeros(n, bool)
    change[idx[keep]] = True
    core = R.SlipCore(R.ticks(rc.refractory_s, dt))
    count = 0
    for k in np.flatnonzero(change | cand).tolist():
        if change[k]:
            core.arm(bool(grasp[k]), bool(opening[k]))
        if cand[k] and core.decide(k, bool(fast[k]), bool(slow[k])) == R.FAST_SLIP:
            count += 1
    return count


def study(d: Path) -> None:
    rates: dict[str, list[dict[int, float]]] = {}
    for path in sorted((d / "sessions").glob("*.h5")):
        r = SessionReader(path)
        cfg = Config.from_toml(r.meta["config_toml"])
        per = {h: [] for h in HOLDS_MS}
        for k in r.trials():
            attrs, sig = r.trial(k)
            t = attrs["duration_s"] if attrs["completed"] else cfg.study.limit_s
            p = R.hold_last_good(np.asarray(sig["pressure"], float))
            for h in HOLDS_MS:
                per[h].append(fast_slips(p, sig["u_open"], cfg, h) / t)
        rates.setdefault(r.meta["condition"], []).append({h: float(np.mean(v)) for h, v in per.items()})
    print(f"### {d}\n\n| arming | standard (1/s) | tactile (1/s) | tactile − standard |\n|---|---|---|---|")
    for h in HOLDS_MS:
        a = np.mean([x[h] for x in rates.get("standard", [])])
        b = np.mean([x[h] for x in rates.get("tactile", [])])
        label = "p ≥ p_g (product)" if h == 1 else f"p ≥ p_g for {h} ms"
        print(f"| {label} | {a:.4f} | {b:.4f} | {b - a:+.4f} |")
    print()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        study(Path(arg))
