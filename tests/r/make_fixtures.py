"""Write the fixture data sets of tests/r/fixtures/ and their permutation label files.

Run from the tree root:  PYTHONPATH=src python tests/r/make_fixtures.py
Then:                    bash tests/r/run_reference.sh    (needs R; writes tests/r/expected/)

Every fixture is drawn from a fixed numpy seed, so re-running reproduces the same files. The
permutation files hold, one line per replicate, the shuffled group codes (0 = standard,
1 = tactile) of the complete cases of the nonparametric MANOVA's variables, exactly as
myotact.stats.permutation_labels(codes, REPS, SEED) produces them; R reads them so that its
permutation p-value is computed on the same replicates.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from myotact.stats import NP_MANOVA_DVS, permutation_labels, read_participants

HERE = Path(__file__).resolve().parent
FIX = HERE / "fixtures"
REPS, SEED = 2000, 0
COLUMNS = ["participant", "condition", "score", "time_remaining", "look_away",
           "exploration_rate", "fast_slip_rate"]


def _frame(rng, n_std, n_tac, *, decimals=None):
    rows = []
    for cond, n, (mu_s, sd_s) in (("standard", n_std, (0.62, 0.25)),
                                  ("tactile", n_tac, (0.80, 0.05))):
        for i in range(n):
            score = float(np.clip(rng.normal(mu_s, sd_s), 0, 1))
            rows.append({
                "participant": f"{cond[0].upper()}{i + 1:02d}", "condition": cond,
                "score": score,
                "time_remaining": float(np.clip(30 * score + rng.normal(0, 4), 0, 60)),
                "look_away": float(np.clip(rng.normal(0.18, 0.1), 0, 1)),
                "exploration_rate": float(rng.normal(0.55 if cond == "standard" else 0.67, 0.12)),
                "fast_slip_rate": float(abs(rng.normal(0.08 if cond == "standard" else 0.07,
                                                       0.02))),
            })
    df = pd.DataFrame(rows, columns=COLUMNS)
    if decimals:
        for col, d in decimals.items():
            df[col] = df[col].round(d)
    return df


def main() -> None:
    FIX.mkdir(exist_ok=True)
    shutil.copyfile("/work/shared/reference/example_study.csv", FIX / "example_study.csv")
    # ties: per-participant means of few trials -> heavily tied values, within and across groups
    rng = np.random.default_rng(101)
    ties = _frame(rng, 10, 10)
    ties["score"] = (np.round(ties["score"] * 6) / 6).round(4)
    ties["time_remaining"] = (np.round(ties["time_remaining"] / 5) * 5)
    ties["look_away"] = ties["look_away"].round(1)
    ties["exploration_rate"] = ties["exploration_rate"].round(1)
    ties["fast_slip_rate"] = ties["fast_slip_rate"].round(2)
    ties.to_csv(FIX / "ties.csv", index=False)
    # missing: NA and empty cells scattered over every metric
    rng = np.random.default_rng(202)
    miss = _frame(rng, 9, 9).round(5).astype(object)
    for col in COLUMNS[2:]:
        for i in rng.choice(18, size=3, replace=False):
            miss.loc[i, col] = "NA" if rng.random() < 0.5 else ""
    miss.to_csv(FIX / "missing.csv", index=False)
    # unequal groups, continuous (no ties: exact Wilcoxon with n = 5 vs 12)
    rng = np.random.default_rng(303)
    _frame(rng, 5, 12).round(6).to_csv(FIX / "unequal.csv", index=False)
    # large: 55 standard (>= 50: R leaves the exact Wilcoxon) vs 14 tactile, no ties
    rng = np.random.default_rng(404)
    _frame(rng, 55, 14).round(6).to_csv(FIX / "large.csv", index=False)
    # wide: 30 + 30 = 60 >= 50 but both groups < 50, no ties: R's wilcox.test is still exact
    rng = np.random.default_rng(454)
    _frame(rng, 30, 30).round(7).to_csv(FIX / "wide.csv", index=False)
    # sparse: tests that cannot be computed (1 standard fast slip rate; constant look-away)
    rng = np.random.default_rng(505)
    sparse = _frame(rng, 6, 6).round(5).astype(object)
    sparse["look_away"] = 0.1
    sparse.loc[1:5, "fast_slip_rate"] = "NA"
    sparse.to_csv(FIX / "sparse.csv", index=False)
    # surveys: integer 0-100 ratings (ties) for the example study; continuous for unequal
    items = ["overall_performance", "mental_effort", "frustration:nonnormal", "time_pressure",
             "physical_effort", "physical_comfort:log1p", "auditory_cues", "visual_cues",
             "somatosensory_cues"]
    for name, base, rnd in (("example_study", "example_study", True), ("unequal", "unequal", False)):
        part = read_participants(FIX / f"{base}.csv")
        rng = np.random.default_rng(606 if rnd else 707)
        sv = part[["participant", "condition"]].copy()
        for k, item in enumerate(items):
            mu = rng.uniform(30, 80)
            x = np.clip(rng.normal(mu, 18, len(sv)), 1, 100)
            sv[item] = np.round(x) if rnd else np.round(x, 3)
        sv = sv.astype(object)
        sv.loc[2, "mental_effort"] = "NA"
        sv.to_csv(FIX / f"survey_{name}.csv", index=False)
    # permutation labels of the np-MANOVA complete cases
    for csv in sorted(FIX.glob("*.csv")):
        if csv.name.startswith("survey_"):
            continue
        df = read_participants(csv)
        cc = df.dropna(subset=list(NP_MANOVA_DVS))
        codes = (cc["condition"] == "tactile").to_numpy().astype(int)
        lines = ["".join(map(str, row)) for block in permutation_labels(codes, REPS, SEED)
                 for row in block]
        (FIX / f"{csv.stem}.perm.txt").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
