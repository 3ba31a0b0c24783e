"""Where the fast slips of a study come from: the recorded state of the hand at each detection.

    PYTHONPATH=src python benchmarks/fast_slip_sources.py STUDY_DIR [STUDY_DIR ...]

For every trial of every session, the fast slips are found as the metric finds them
(:func:`myotact.control.detect_slips` on the recorded ``pressure`` and ``u_open``, the
study's own config) and each is put in one class by the recorded truth at its tick:

* ``open-hand bump`` — aperture > 6 cm: the thumb pad of a still-open hand struck the object
  (no finger is round it yet), the pressure spiked ≥ p_g and fell;
* ``while closing`` — the closing command was on 5 ms before (the fingers closing on it);
* ``held, lifted`` — the object is more than 1 cm above its start height;
* ``closed, not lifted`` — the rest (the hand closed on the object in a bin or on the plate).

Also: **open-hand bump episodes** (runs of pressure ≥ p_g with the hand open, closer than
0.3 s joined) per second and the fast slips per episode (the tactile reflex's pulse can end
an episode's rattle; without it each drop of the rattle is detected again after the
refractory period). Rates are per second of trial time (60 s for a failed trial), per group.
"""
import sys
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from myotact.config import Config
from myotact.control import detect_slips
from myotact.study.recording import SessionReader

CLASSES = ("open-hand bump", "while closing", "held, lifted", "closed, not lifted")


def classify(sig: dict, i: int) -> str:
    z = sig["object_pos"][:, 2]
    if sig["aperture"][i] > 0.06:
        return "open-hand bump"
    if sig["u_close"][max(0, i - 5)] > 0.02:
        return "while closing"
    if z[i] - z[0] > 0.01:
        return "held, lifted"
    return "closed, not lifted"


def bump_episodes(p: np.ndarray, aperture: np.ndarray, p_g: float) -> list[tuple[int, int]]:
    on = np.flatnonzero((p[1:] >= p_g) & (p[:-1] < p_g) & (aperture[1:] > 0.06)) + 1
    eps: list[list[int]] = []
    for i in on:
        if eps and i - eps[-1][1] <= 300:
            eps[-1][1] = int(i)
        else:
            eps.append([int(i), int(i)])
    return [(a, b) for a, b in eps]


def study(d: Path) -> None:
    count: dict[str, Counter] = defaultdict(Counter)
    time_s: Counter = Counter()
    cfg = None
    for path in sorted((d / "sessions").glob("*.h5")):
        r = SessionReader(path)
        cfg = Config.from_toml(r.meta["config_toml"]) if cfg is None else cfg
        cond = r.meta["condition"]
        limit = cfg.study.limit_s
        for k in r.trials():
            attrs, sig = r.trial(k)
            time_s[cond] += attrs["duration_s"] if attrs["completed"] else limit
            fast = np.asarray(detect_slips(sig["pressure"], cfg, u_open=sig["u_open"]).fast)
            c = count[cond]
            c["fast slips"] += fast.size
            for i in fast:
                c[classify(sig, int(i))] += 1
            for a, b in bump_episodes(sig["pressure"], sig["aperture"], cfg.reflex.p_grasp_v):
                c["bump episodes"] += 1
                c["slips in bump episodes"] += int(np.sum((fast >= a) & (fast <= b + 300)))
    print(f"### {d}\n")
    print("| per second | " + " | ".join(sorted(count)) + " |")
    print("|---" * (1 + len(count)) + "|")
    for row in ("fast slips", *CLASSES, "bump episodes"):
        print(f"| {row} | " + " | ".join(f"{count[c][row] / time_s[c]:.4f}"
                                          for c in sorted(count)) + " |")
    print("| fast slips per bump episode | " + " | ".join(
        f"{count[c]['slips in bump episodes'] / max(1, count[c]['bump episodes']):.2f}"
        for c in sorted(count)) + " |\n")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for arg in sys.argv[1:]:
        study(Path(arg))
