"""The shared reference: example_study.csv against R's example_study.R.json (from the lead).

tests/r/shared_example_study.R.json is a verbatim copy of
/work/shared/reference/example_study.R.json; its keys differ from stats.json, so each field is
mapped here explicitly.
"""
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from myotact.stats import NP_MANOVA_DVS, analyse, read_participants
from myotact.stats.np_manova import ats_batch

R_DIR = Path(__file__).resolve().parents[1] / "r"
REF = json.loads((R_DIR / "shared_example_study.R.json").read_text())
RTOL = 1e-6


def close(a, b):
    return math.isfinite(a) and abs(a - b) <= RTOL * max(abs(a), abs(b))


@pytest.fixture(scope="module")
def res():
    df = read_participants(R_DIR / "fixtures" / "example_study.csv")
    return analyse(df, permutations=10000, seed=0), analyse(df, permutations=0,
                                                            levene_center="mean")


def test_levene_both_centres(res):
    med, mean = res
    for metric, ref in REF["levene"].items():
        for centre, ours in (("median", med.levene[metric]), ("mean", mean.levene[metric])):
            r = ref[centre]
            assert ours.n == ref["n"] and ours.center == centre
            assert (ours.df1, ours.df2) == (r["df1"], r["df2"])
            assert close(ours.statistic, r["F"]) and close(ours.pvalue, r["p"]), (metric, centre)


def test_manova(res):
    m = res[0].manova
    assert m.n == REF["manova_score_time"]["n"]
    for key, name in (("pillai", "Pillai"), ("wilks", "Wilks"),
                      ("hotelling_lawley", "Hotelling-Lawley"), ("roy", "Roy")):
        ours, r = getattr(m, key), REF["manova_score_time"][name]
        for a, b in ((ours.statistic, r["statistic"]), (ours.F, r["approx_F"]),
                     (ours.df1, r["df1"]), (ours.df2, r["df2"]), (ours.pvalue, r["p"])):
            assert close(a, b), (key, a, b)


def test_lda(res):
    for key, r in REF["lda"].items():
        ours = res[0].lda[key]
        assert ours.n == r["n"] and list(ours.dvs) == r["vars"]
        a = np.array([ours.coefficients[v] for v in r["vars"]])
        b = np.array([r["coefficients"][v] for v in r["vars"]])
        sign = np.sign(a @ b)       # LD1's sign is arbitrary in MASS
        np.testing.assert_allclose(a, sign * b, rtol=RTOL)
        assert close(ours.error_resubstitution, r["resub_error"])
        assert close(ours.error_loo, r["loo_error"])
        for g in ("standard", "tactile"):
            assert close(ours.prior[g], r["prior"][g])
            np.testing.assert_allclose(ours.group_means[g], r["means"][g], rtol=RTOL)


def test_welch(res):
    for metric, r in REF["welch"].items():
        w = res[0].welch[metric]
        for a, b in ((w.statistic, r["t"]), (w.df, r["df"]), (w.pvalue, r["p"]), (w.r, r["r"]),
                     (w.mean_standard, r["groups"]["standard"]["mean"]),
                     (w.se_standard, r["groups"]["standard"]["se"]),
                     (w.mean_tactile, r["groups"]["tactile"]["mean"]),
                     (w.se_tactile, r["groups"]["tactile"]["se"])):
            assert close(a, b), (metric, a, b)
        assert (w.n_standard, w.n_tactile) == (r["groups"]["standard"]["n"],
                                               r["groups"]["tactile"]["n"])


def test_wilcoxon(res):
    for metric, r in REF["wilcoxon"].items():
        w = res[0].wilcoxon[metric]
        assert w.n == r["n"] and w.statistic == r["W"] and w.exact == r["exact"]
        assert close(w.pvalue, r["p"]) and close(w.z, r["z"])
        # R's JSON has r = |z|/sqrt(N); SYSTEM.md §9 wants it signed like z
        assert close(abs(w.r), r["r"]) and math.copysign(1, w.r) == math.copysign(1, r["z"])


def test_np_manova_statistics(res):
    npm, r = res[0].np_manova, REF["np_manova"]
    assert npm.n == r["n"] and list(npm.dvs) == r["vars"] and dict(npm.group_n) == r["group_n"]
    ats = npm.anova_type
    for a, b in ((ats.statistic, r["ATS"]["statistic"]), (ats.df1, r["ATS"]["df1"]),
                 (ats.df2, r["ATS"]["df2"]), (ats.pvalue, r["ATS"]["p"]),
                 (ats.pvalue_df2_inf, r["ATS"]["p_df2_inf"])):
        assert close(a, b), ("ATS", a, b)
    for key, name, crit in (("lawley_hotelling_type", "LH", "U"), ("pillai_type", "BNP", "V"),
                            ("wilks_type", "WL", "lambda")):
        t = getattr(npm, key)
        for a, b in ((t.statistic, r[name]["statistic"]), (t.df1, r[name]["df1"]),
                     (t.df2, r[name]["df2"]), (t.pvalue, r[name]["p"]),
                     (t.criterion, r[name][crit])):
            assert close(a, b), (key, a, b)
    assert npm.npmv_would_return_only_ats == r["npmv_would_return_only_ATS"]
    for g, effects in r["relative_effects"].items():
        for dv, value in effects.items():
            assert close(npm.relative_effects[g][dv], value), (g, dv)


def test_np_manova_permutation_agrees_with_full_enumeration(res):
    """R's permutation p used R's RNG (seed 1), so it cannot be matched replicate by replicate.
    Instead: the exact permutation p over all C(14, 6) = 3003 relabellings, and our 10 000-rep
    Monte Carlo p must agree within Monte Carlo error; R's value is within 3 SE too."""
    df = read_participants(R_DIR / "fixtures" / "example_study.csv").dropna(
        subset=list(NP_MANOVA_DVS))
    from scipy.stats import rankdata
    y = df[list(NP_MANOVA_DVS)].to_numpy()
    ranks = np.column_stack([rankdata(y[:, j]) for j in range(y.shape[1])])
    codes = (df.condition == "tactile").to_numpy().astype(int)
    labels = []
    for std in itertools.combinations(range(len(codes)), int(np.sum(codes == 0))):
        row = np.ones(len(codes), dtype=int)
        row[list(std)] = 0
        labels.append(row)
    f_all = ats_batch(ranks, np.array(labels), 2)
    f_obs = ats_batch(ranks, codes, 2)[0]
    assert close(f_obs, REF["np_manova"]["ATS"]["statistic"])
    p_exact = float(np.mean(f_all >= f_obs * (1 - 1e-10)))
    perm = res[0].np_manova.permutation
    assert perm.reps == 10000 and perm.seed == 0
    se = math.sqrt(p_exact * (1 - p_exact) / perm.reps)
    assert abs(perm.pvalue - p_exact) < 4 * se, (perm.pvalue, p_exact)
    assert abs(REF["np_manova"]["permutation"]["p_plus1"]["ATS"] - p_exact) < 3 * se
