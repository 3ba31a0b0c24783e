"""What if slip detection were armed only by a grasp *held* for H ms? (not the product's rule)

    PYTHONPATH=src python benchmarks/fast_slip_arming_whatif.py STUDY_DIR [STUDY_DIR ...]

SYSTEM.md §9 arms the detector in the first tick with ``pressure ≥ p_grasp_v``; a spike of a
few ms (the thumb pad striking the object) therefore arms it. This script re-runs the
detector's own core (``myotact.control.reflex._detect``, which :func:`detect_slips` runs) on
a study's recordings with the arming input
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
    """Fast slips of clean pressure ``p`` with arming by ``p ≥ p_g`` held for ``hold`` ticks."""
    grasp = p >= cfg.reflex.p_grasp_v
    if hold > 1:
        grasp = np.convolve(grasp.astype(int), np.ones(hold, int))[:p.size] >= hold
    opening = np.nan_to_num(np.asarray(u_open, float)) > 0
    return int(R._detect(p, grasp, opening, cfg, 0.001).fast.size)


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
