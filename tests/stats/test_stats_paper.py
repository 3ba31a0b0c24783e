"""The paper's own numbers, where they determine a result (paper §III, Results)."""
import numpy as np
import pytest

from myotact.stats import manova, read_participants, welch_from_summary

from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "r" / "fixtures" / "example_study.csv"


def _scaled_to_trace(trace):
    """The example's (score, time_remaining) with the tactile group moved along the mean
    difference so that the Hotelling–Lawley trace is ``trace`` (E unchanged, T ∝ |shift|²)."""
    df = read_participants(EXAMPLE)
    y = df[["score", "time_remaining"]].to_numpy()
    g = df["condition"].to_numpy()
    t0 = manova(y, g, ("score", "time_remaining")).hotelling_lawley.statistic
    d = y[g == "tactile"].mean(axis=0) - y[g == "standard"].mean(axis=0)
    y = y.copy()
    y[g == "tactile"] += (np.sqrt(trace / t0) - 1) * d
    return manova(y, g, ("score", "time_remaining"))


def test_hotelling_lawley_trace_1_93_gives_F_2_13_12_56():
    """Paper: "T = 1.9, F(2,13) = 12.56, p < 0.001" for N = 16, two DVs (issue: T = 1.93)."""
    m = _scaled_to_trace(1.93)
    hl = m.hotelling_lawley
    assert hl.statistic == pytest.approx(1.93, rel=1e-12)
    assert (hl.df1, hl.df2) == (2, 13)
    # T rounded to 1.93 spans F in [12.51, 12.58): 12.56 is inside, 12.45 or 12.7 would not be
    assert abs(hl.F - 12.56) < 0.05
    assert hl.pvalue < 0.001
    # and the reported F(2,13) = 12.56 gives back T = 1.93 to two decimals
    back = _scaled_to_trace(12.56 * 2 / 13).hotelling_lawley
    assert back.F == pytest.approx(12.56, rel=1e-9)
    assert round(back.statistic, 2) == 1.93
    # for two groups all four criteria give the same exact F
    for crit in (m.pillai, m.wilks, m.roy):
        assert crit.F == pytest.approx(hl.F, rel=1e-9)


def test_welch_time_remaining_from_reported_means_and_ses():
    """Paper: time remaining M = 16.9, SE = 3.74 (standard) vs M = 18.6, SE = 0.78 (tactile),
    8 per group: t(7.61) = -0.45, r = 0.16."""
    w = welch_from_summary(16.9, 3.74, 8, 18.6, 0.78, 8)
    # t = -1.7/sqrt(3.74² + 0.78²) = -0.44497...: -0.45 to the paper's two decimals (the
    # published means are themselves rounded to 0.1, which moves t by up to ±0.03)
    assert w.statistic == pytest.approx(-0.45, abs=0.0051)
    assert round(w.df, 2) == 7.61
    assert round(w.r, 2) == 0.16
    assert w.pvalue > 0.05          # "This difference was not significant"


def test_welch_from_summary_equals_welch_on_data():
    from myotact.stats import welch

    rng = np.random.default_rng(3)
    a, b = rng.normal(0, 2, 9), rng.normal(1, 0.5, 7)
    full = welch(a, b)
    summ = welch_from_summary(a.mean(), a.std(ddof=1) / 3, 9, b.mean(),
                              b.std(ddof=1) / np.sqrt(7), 7)
    for key in ("statistic", "df", "pvalue", "r"):
        assert getattr(summ, key) == pytest.approx(getattr(full, key), rel=1e-12)
