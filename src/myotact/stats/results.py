"""Typed, immutable results of the statistical tests.

Every result is a frozen dataclass with ``.to_dict()`` giving its block of ``stats.json``
(SYSTEM.md §9). A test that cannot be computed (too few participants, zero variance, a singular
matrix...) is a :class:`NotComputable` carrying the reason, never a NaN dressed up as a number;
its JSON is ``{"n": N, "not_computable": true, "reason": "..."}``.

Every result has ``computable`` (True except for :class:`NotComputable`), ``n`` (the number of
participants the test used: complete cases of its own variables) and ``method`` (what was
computed, and which R function it matches).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar, Mapping

__all__ = [
    "NotComputable", "LeveneResult", "WelchResult", "WilcoxonResult", "ManovaTest",
    "ManovaResult", "LdaResult", "NpManovaTest", "NpPermutation", "NpManovaResult",
    "GroupSummary", "SurveyItemResult", "SurveyStats", "StudyStats", "frozen_mapping",
]


def frozen_mapping(items: Mapping[str, Any] | None = None) -> Mapping[str, Any]:
    """A read-only mapping (insertion order kept) for the fields of frozen results."""
    return MappingProxyType(dict(items or {}))


def _block(value: Any) -> Any:
    return value.to_dict() if hasattr(value, "to_dict") else value


@dataclass(frozen=True)
class NotComputable:
    """A test that could not be computed on these data, and why."""

    test: str
    reason: str
    n: int
    method: str = ""
    computable: ClassVar[bool] = False

    def to_dict(self) -> dict:
        return {"n": int(self.n), "not_computable": True, "reason": self.reason}


@dataclass(frozen=True)
class LeveneResult:
    """Levene's test of equal variances (car::leveneTest)."""

    n: int
    center: str                 # "median" (Brown–Forsythe, car's default) or "mean"
    statistic: float            # F
    df1: int
    df2: int
    pvalue: float
    method: str = ""
    computable: ClassVar[bool] = True

    @property
    def df(self) -> tuple[int, int]:
        return (self.df1, self.df2)

    def to_dict(self) -> dict:
        return {"n": int(self.n), "center": self.center, "statistic": float(self.statistic),
                "df1": int(self.df1), "df2": int(self.df2), "pvalue": float(self.pvalue)}


@dataclass(frozen=True)
class WelchResult:
    """Welch's two-sample t-test, standard − tactile (R t.test(x_standard, x_tactile))."""

    n: int
    statistic: float            # t
    df: float
    pvalue: float
    r: float                    # effect size sqrt(t²/(t² + df))
    mean_standard: float
    se_standard: float
    mean_tactile: float
    se_tactile: float
    n_standard: int
    n_tactile: int
    method: str = ""
    computable: ClassVar[bool] = True

    @property
    def effect_size(self) -> float:
        return self.r

    def to_dict(self) -> dict:
        return {"n": int(self.n), "statistic": float(self.statistic), "df": float(self.df),
                "pvalue": float(self.pvalue), "r": float(self.r),
                "mean_standard": float(self.mean_standard), "se_standard": float(self.se_standard),
                "mean_tactile": float(self.mean_tactile), "se_tactile": float(self.se_tactile)}


@dataclass(frozen=True)
class WilcoxonResult:
    """Wilcoxon rank-sum test (R wilcox.test(x_standard, x_tactile)), W and R's default p."""

    n: int
    statistic: float            # R's W = rank sum of standard − n1(n1+1)/2
    pvalue: float
    r: float                    # z/sqrt(N), z signed (positive: standard ranks higher)
    z: float                    # normal approximation, tie- and continuity-corrected
    exact: bool                 # True: p from the exact null distribution (R's rule)
    n_standard: int
    n_tactile: int
    method: str = ""
    computable: ClassVar[bool] = True

    @property
    def effect_size(self) -> float:
        return self.r

    def to_dict(self) -> dict:
        return {"n": int(self.n), "statistic": float(self.statistic),
                "pvalue": float(self.pvalue), "r": float(self.r)}


@dataclass(frozen=True)
class ManovaTest:
    """One of the four MANOVA criteria with R summary.manova's F approximation."""

    name: str                   # "pillai" | "wilks" | "hotelling_lawley" | "roy"
    statistic: float
    F: float
    df1: float
    df2: float
    pvalue: float
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"statistic": float(self.statistic), "F": float(self.F), "df1": float(self.df1),
                "df2": float(self.df2), "pvalue": float(self.pvalue)}


@dataclass(frozen=True)
class ManovaResult:
    """One-way MANOVA (R manova() + summary.manova) of ``dvs`` by condition."""

    dvs: tuple[str, ...]
    n: int
    pillai: ManovaTest
    wilks: ManovaTest
    hotelling_lawley: ManovaTest
    roy: ManovaTest
    method: str = ""
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"dvs": list(self.dvs), "n": int(self.n), "pillai": self.pillai.to_dict(),
                "wilks": self.wilks.to_dict(), "hotelling_lawley": self.hotelling_lawley.to_dict(),
                "roy": self.roy.to_dict()}


@dataclass(frozen=True)
class LdaResult:
    """Linear discriminant analysis (MASS::lda) of condition on ``dvs``.

    ``coefficients`` are MASS's scaling of LD1: the pooled within-group variance of the
    discriminant is 1. Their common sign is arbitrary in R; here it is fixed so that the tactile
    group's mean discriminant score is above the standard group's.
    """

    dvs: tuple[str, ...]
    n: int
    coefficients: Mapping[str, float]
    error_resubstitution: float
    error_loo: float
    prior: Mapping[str, float]
    group_means: Mapping[str, tuple[float, ...]]
    method: str = ""
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"dvs": list(self.dvs), "n": int(self.n),
                "coefficients": {k: float(v) for k, v in self.coefficients.items()},
                "error_resubstitution": float(self.error_resubstitution),
                "error_loo": float(self.error_loo)}


@dataclass(frozen=True)
class NpManovaTest:
    """One statistic of the nonparametric MANOVA (reference/np_manova.md)."""

    name: str                   # "anova_type" | "wilks_type" | "lawley_hotelling_type" | "pillai_type"
    statistic: float            # the F statistic
    df1: float
    df2: float
    pvalue: float
    pvalue_df2_inf: float | None = None     # ANOVA-type only: against F(df1, inf)
    criterion: float | None = None          # Lambda, U or V behind the F (None for the ATS)
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        d = {"statistic": float(self.statistic), "df1": float(self.df1), "df2": float(self.df2),
             "pvalue": float(self.pvalue)}
        if self.pvalue_df2_inf is not None:
            d["pvalue_df2_inf"] = float(self.pvalue_df2_inf)
        return d


@dataclass(frozen=True)
class NpPermutation:
    """Permutation p-value of the ANOVA-type statistic: (#{F* ≥ F} + 1)/(reps + 1)."""

    reps: int
    seed: int
    pvalue: float
    count_ge: int               # #{F* ≥ F}
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"reps": int(self.reps), "seed": int(self.seed), "pvalue": float(self.pvalue)}


@dataclass(frozen=True)
class NpManovaResult:
    """Rank-based MANOVA (Munzel & Brunner 2000; npmv::nonpartest formulas)."""

    dvs: tuple[str, ...]
    n: int
    group_n: Mapping[str, int]
    anova_type: NpManovaTest | NotComputable
    wilks_type: NpManovaTest | NotComputable
    lawley_hotelling_type: NpManovaTest | NotComputable
    pillai_type: NpManovaTest | NotComputable
    permutation: NpPermutation | NotComputable
    relative_effects: Mapping[str, Mapping[str, float]]     # group -> dv -> (Rbar - 1/2)/N
    npmv_would_return_only_ats: bool
    method: str = ""
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"dvs": list(self.dvs), "n": int(self.n),
                "anova_type": self.anova_type.to_dict(),
                "wilks_type": self.wilks_type.to_dict(),
                "lawley_hotelling_type": self.lawley_hotelling_type.to_dict(),
                "pillai_type": self.pillai_type.to_dict(),
                "permutation": self.permutation.to_dict()}


@dataclass(frozen=True)
class GroupSummary:
    """Descriptive statistics of one group for a Table-I-like row (raw scale)."""

    n: int
    mean: float | None = None
    se: float | None = None
    median: float | None = None
    iqr: float | None = None    # R's IQR(): quantile type 7

    def to_dict(self) -> dict:
        d: dict[str, Any] = {"n": int(self.n)}
        for key in ("mean", "se", "median", "iqr"):
            value = getattr(self, key)
            if value is not None:
                d[key] = float(value)
        return d


@dataclass(frozen=True)
class SurveyItemResult:
    """The analysis of one survey rating item."""

    item: str
    test: str                   # "welch" | "wilcoxon"
    transform: str              # "none" | "log" | "log1p"
    n: int
    levene: LeveneResult | NotComputable
    comparison: WelchResult | WilcoxonResult | NotComputable
    standard: GroupSummary
    tactile: GroupSummary
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"test": self.test, "transform": self.transform, "n": int(self.n),
                "levene": self.levene.to_dict(), self.test: self.comparison.to_dict(),
                "summary": {"standard": self.standard.to_dict(),
                            "tactile": self.tactile.to_dict()}}

    def table_row(self) -> dict:
        """One row of a Table-I-like table (numbers unrounded; text columns formatted)."""
        cmp = self.comparison
        if not cmp.computable:
            statistic, p, r = "not computable", None, None
        elif self.test == "welch":
            statistic, p, r = f"t({cmp.df:.3g}) = {cmp.statistic:.2f}", cmp.pvalue, cmp.r
        else:
            statistic, p, r = f"W = {cmp.statistic:g}", cmp.pvalue, cmp.r
        if self.test == "welch":
            cells = {"standard_center": self.standard.mean, "standard_spread": self.standard.se,
                     "tactile_center": self.tactile.mean, "tactile_spread": self.tactile.se,
                     "center": "mean", "spread": "SE"}
        else:
            cells = {"standard_center": self.standard.median,
                     "standard_spread": self.standard.iqr,
                     "tactile_center": self.tactile.median, "tactile_spread": self.tactile.iqr,
                     "center": "median", "spread": "IQR"}
        return {"item": self.item, **cells, "statistic": statistic, "p": p, "r": r,
                "transform": self.transform}


@dataclass(frozen=True)
class SurveyStats:
    """The survey analysis: one :class:`SurveyItemResult` per item, in the CSV's order."""

    n_participants: int
    items: Mapping[str, SurveyItemResult]
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        return {"n_participants": int(self.n_participants),
                "items": {k: v.to_dict() for k, v in self.items.items()}}

    def table(self):
        """Table I of the paper as a pandas DataFrame (one row per item)."""
        import pandas as pd

        return pd.DataFrame([item.table_row() for item in self.items.values()]).set_index("item")


@dataclass(frozen=True)
class StudyStats:
    """All the statistics of a study; ``to_dict()`` is stats.json (SYSTEM.md §9)."""

    n_participants: int
    levene: Mapping[str, LeveneResult | NotComputable]
    manova: ManovaResult | NotComputable
    lda: Mapping[str, LdaResult | NotComputable]
    welch: Mapping[str, WelchResult | NotComputable]
    wilcoxon: Mapping[str, WilcoxonResult | NotComputable]
    np_manova: NpManovaResult | NotComputable
    survey: SurveyStats | None = None
    computable: ClassVar[bool] = True

    def to_dict(self) -> dict:
        d = {"n_participants": int(self.n_participants),
             "levene": {k: v.to_dict() for k, v in self.levene.items()},
             "manova": self.manova.to_dict(),
             "lda": {k: v.to_dict() for k, v in self.lda.items()},
             "welch": {k: v.to_dict() for k, v in self.welch.items()},
             "wilcoxon": {k: v.to_dict() for k, v in self.wilcoxon.items()},
             "np_manova": self.np_manova.to_dict()}
        if self.survey is not None:
            d["survey"] = self.survey.to_dict()
        return d
