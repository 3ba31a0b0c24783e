"""Speed of the nonparametric-MANOVA permutation test and of analyse().

    PYTHONPATH=src python benchmarks/stats_permutation.py

Prints: wall time of 10 000 replicates (vectorised, N = 14 and N = 160), of the same
replicates recomputed one by one with the matrix formulas (the baseline, as npmv does it),
their ratio, and analyse() on the example study with the default 10 000 replicates.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from scipy.stats import rankdata

from myotact.stats import NP_MANOVA_DVS, analyse, np_manova, permutation_labels, read_participants
from myotact.stats.np_manova import ats_batch, np_statistics

EXAMPLE = Path(__file__).resolve().parents[1] / "tests" / "r" / "fixtures" / "example_study.csv"


def best(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    df = read_participants(EXAMPLE)
    cc = df.dropna(subset=list(NP_MANOVA_DVS))
    cases = {"example N=14": (cc[list(NP_MANOVA_DVS)].to_numpy(), cc["condition"].to_numpy())}
    rng = np.random.default_rng(0)
    cases["simulated N=160"] = (rng.normal(size=(160, 3)),
                                np.array(["standard"] * 80 + ["tactile"] * 80))
    reps = 10_000
    for name, (y, g) in cases.items():
        vec = best(lambda: np_manova(y, g, NP_MANOVA_DVS, permutations=reps, seed=0))
        none = best(lambda: np_manova(y, g, NP_MANOVA_DVS, permutations=0, seed=0))
        ranks = np.column_stack([rankdata(c) for c in y.T])
        codes = (g == "tactile").astype(int)
        base_reps = 1000

        def baseline():
            for block in permutation_labels(codes, base_reps, 0):
                for row in block:
                    np_statistics(ranks, row, 2)

        def row_by_row():
            for block in permutation_labels(codes, base_reps, 0):
                for row in block:
                    ats_batch(ranks, row, 2)

        base = best(baseline, repeat=1) * reps / base_reps
        rows = best(row_by_row, repeat=1) * reps / base_reps
        perm = vec - none
        print(f"{name}: {reps} replicates vectorised {perm * 1e3:.1f} ms "
              f"(np_manova total {vec * 1e3:.1f} ms); baselines (extrapolated from {base_reps}): "
              f"all four statistics per replicate as npmv {base:.2f} s (x{base / perm:.0f}), "
              f"ATS only, one replicate per call {rows:.2f} s (x{rows / perm:.0f})")
    t = best(lambda: analyse(df, permutations=reps, seed=0))
    print(f"analyse(example_study, permutations={reps}): {t * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
