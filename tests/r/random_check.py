"""Compare myotact.stats with R on freshly drawn random data sets (needs Rscript; not a test).

    PYTHONPATH=src python tests/r/random_check.py [N_SETS] [FIRST_SEED]

Each set has random group sizes (2..40 per group), random rounding (ties), random missing cells
and sometimes a constant column; every field of stats.json (and the survey block) is compared
at 1e-6 relative, as in tests/stats/test_stats_against_r.py. Prints one line per set and a
summary; exits non-zero on any mismatch.
"""
from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import warnings

import numpy as np
import pandas as pd

from myotact.stats import NP_MANOVA_DVS, analyse, permutation_labels, read_participants

HERE = Path(__file__).resolve().parent
spec = importlib.util.spec_from_file_location(
    "_cmp", HERE.parent / "stats" / "test_stats_against_r.py")
_cmp = importlib.util.module_from_spec(spec)
spec.loader.exec_module(_cmp)
REPS = 300


def draw(seed: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    rng = np.random.default_rng(seed)
    n_s, n_t = rng.integers(2, 41, size=2)
    n = n_s + n_t
    cond = ["standard"] * n_s + ["tactile"] * n_t
    df = pd.DataFrame({"participant": [f"P{i:03d}" for i in range(n)], "condition": cond})
    shift = np.r_[np.zeros(n_s), np.full(n_t, rng.normal(0, 1))]
    for col in ("score", "time_remaining", "look_away", "exploration_rate", "fast_slip_rate"):
        x = rng.normal(0, rng.uniform(0.2, 2), n) + shift * rng.uniform(0, 1)
        if rng.random() < 0.4:
            x = np.round(x, int(rng.integers(0, 2)))
        if col == "look_away" and rng.random() < 0.2:
            # constant: univariate tests only (R's manova runs on the rounding noise of a
            # constant DV's residuals, where myotact reports "singular"; see docs/stats.md)
            x = np.full(n, 1.5)
        x = x.astype(object)
        x[rng.random(n) < rng.uniform(0, 0.25)] = "NA"
        df[col] = x
    sv = df[["participant", "condition"]].copy()
    for item in ("mental_effort", "time_pressure", "visual_cues", "frustration:nonnormal:log"):
        x = np.clip(rng.normal(50, 20, n), 1, 100)
        sv[item] = np.round(x) if rng.random() < 0.5 else np.round(x, 3)
    return df, sv


def main() -> int:
    warnings.simplefilter("ignore", RuntimeWarning)
    sets = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    first = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    bad = known = 0
    fields_total = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for seed in range(first, first + sets):
            df, sv = draw(seed)
            csv, svc, perm, out = (tmp / f"{seed}.csv", tmp / f"{seed}.survey.csv",
                                   tmp / f"{seed}.perm.txt", tmp / f"{seed}.json")
            df.to_csv(csv, index=False)
            sv.to_csv(svc, index=False)
            parts = read_participants(csv)
            cc = parts.dropna(subset=list(NP_MANOVA_DVS))
            codes = (cc["condition"] == "tactile").to_numpy().astype(int)
            lines = ["".join(map(str, r)) for b in permutation_labels(codes, REPS, 0) for r in b]
            perm.write_text("\n".join(lines) + "\n")
            subprocess.run(["Rscript", str(HERE / "reference.R"), str(csv), str(perm), str(out),
                            str(svc)], check=True, capture_output=True)
            ref = json.loads(out.read_text())
            ref = {k: v for k, v in ref.items() if k not in ("levene_mean", "meta")}
            ours = analyse(parts, permutations=REPS, seed=0, survey=svc).to_dict()
            fields: list[str] = []
            try:
                _cmp.compare(ours, ref, f"set{seed}", fields)
                status = "ok"
            except AssertionError as exc:
                msg = str(exc).splitlines()[0]
                if "myotact says" in msg and "is singular" in msg:
                    known += 1      # documented: R answers from rounding residue there
                    status = f"documented deviation: {msg[:160]}"
                else:
                    bad += 1
                    status = f"MISMATCH {msg}"
            fields_total += len(fields)
            n_nc = json.dumps(ours).count('"not_computable"')
            print(f"seed {seed}: N = {len(parts)}, {len(fields)} fields, "
                  f"{n_nc} not computable: {status}")
    print(f"{sets - bad - known}/{sets} sets agree with R in every field, {known} with a "
          f"documented deviation, {bad} mismatches ({fields_total} fields compared)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
