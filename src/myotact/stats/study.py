"""``analyse``: every statistic of the paper on a participants table -> :class:`StudyStats`."""
from __future__ import annotations

import numpy as np
import pandas as pd

from .io import METRICS, StatsInputError, validate_participants
from .multivariate import lda, manova
from .np_manova import np_manova
from .results import StudyStats, frozen_mapping
from .survey import analyse_survey, coerce_survey
from .univariate import levene, welch, wilcoxon

__all__ = ["analyse", "MANOVA_DVS", "LDA_DVS", "NP_MANOVA_DVS"]

MANOVA_DVS = ("score", "time_remaining")
LDA_DVS = {"score_time": ("score", "time_remaining"),
           "explore_slip_score": ("exploration_rate", "fast_slip_rate", "score")}
NP_MANOVA_DVS = ("score", "fast_slip_rate", "exploration_rate")


def _groups(df: pd.DataFrame, metric: str) -> tuple[np.ndarray, np.ndarray]:
    x = df[metric].to_numpy(dtype=float)
    ok = np.isfinite(x)
    cond = df["condition"].to_numpy()
    return x[ok & (cond == "standard")], x[ok & (cond == "tactile")]


def analyse(participants: pd.DataFrame, *, permutations: int = 10000, seed: int = 0,
            survey=None, levene_center: str = "median") -> StudyStats:
    """The paper's statistics (§II-E) of a participants table (columns of participants.csv).

    Each test uses the complete cases of its own variables and reports its ``n``; a test that
    cannot be computed is a NotComputable with the reason. ``survey``: None, a survey CSV path,
    a DataFrame with (tagged) item columns, or ``(frame, items)`` from ``read_survey``.
    Raises :class:`StatsInputError` on malformed input (missing column, unknown condition,
    text in a number column, duplicate participant).
    """
    if isinstance(permutations, bool) or int(permutations) != permutations or permutations < 0:
        raise StatsInputError(f"permutations must be a whole number >= 0, got {permutations!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise StatsInputError(f"seed must be a whole number >= 0, got {seed!r}")
    df = validate_participants(participants)
    cond = df["condition"].to_numpy()
    lev = {m: levene(*_groups(df, m), center=levene_center) for m in METRICS}
    wel = {m: welch(*_groups(df, m)) for m in METRICS}
    wil = {m: wilcoxon(*_groups(df, m)) for m in METRICS}
    man = manova(df[list(MANOVA_DVS)].to_numpy(dtype=float), cond, MANOVA_DVS)
    lds = {k: lda(df[list(v)].to_numpy(dtype=float), cond, v) for k, v in LDA_DVS.items()}
    npm = np_manova(df[list(NP_MANOVA_DVS)].to_numpy(dtype=float), cond, NP_MANOVA_DVS,
                    permutations=int(permutations), seed=int(seed))
    sur = None
    if survey is not None:
        frame, items = coerce_survey(survey)
        _check_survey_conditions(df, frame)
        sur = analyse_survey(frame, items)
    return StudyStats(n_participants=len(df), levene=frozen_mapping(lev), manova=man,
                      lda=frozen_mapping(lds), welch=frozen_mapping(wel),
                      wilcoxon=frozen_mapping(wil), np_manova=npm, survey=sur)


def _check_survey_conditions(df: pd.DataFrame, survey: pd.DataFrame) -> None:
    known = dict(zip(df["participant"], df["condition"]))
    for pid, cond in zip(survey["participant"], survey["condition"]):
        if pid in known and known[pid] != cond:
            raise StatsInputError(f"survey: participant {pid!r} is {cond!r} in the survey but "
                                  f"{known[pid]!r} in the participants table")
