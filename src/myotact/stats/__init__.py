"""myotact.stats — the paper's statistics, as R computes them (car, MASS, stats, npmv formulas).

Imports nothing of myotact but itself: it analyses real studies too.

>>> from myotact.stats import analyse, read_participants
>>> result = analyse(read_participants("participants.csv"), permutations=10000, seed=0)
>>> result.to_dict()            # the stats.json of SYSTEM.md §9

See docs/stats.md for the conventions and the JSON of tests that cannot be computed.
"""
from .io import (CONDITIONS, METRICS, PAPER_SURVEY_DEFAULTS, PARTICIPANT_COLUMNS,
                 StatsInputError, SurveyItem, parse_survey, read_participants, read_survey,
                 validate_participants)
from .multivariate import lda, manova
from .np_manova import np_manova, permutation_labels
from .results import (GroupSummary, LdaResult, LeveneResult, ManovaResult, ManovaTest,
                      NotComputable, NpManovaResult, NpManovaTest, NpPermutation,
                      StudyStats, SurveyItemResult, SurveyStats, WelchResult, WilcoxonResult)
from .study import LDA_DVS, MANOVA_DVS, NP_MANOVA_DVS, analyse
from .survey import analyse_survey
from .univariate import levene, welch, welch_from_summary, wilcoxon

__all__ = [
    "analyse", "StudyStats", "read_participants", "validate_participants", "read_survey",
    "parse_survey", "analyse_survey", "SurveyItem", "PAPER_SURVEY_DEFAULTS", "StatsInputError",
    "levene", "welch", "welch_from_summary", "wilcoxon", "manova", "lda", "np_manova",
    "permutation_labels", "NotComputable", "LeveneResult", "WelchResult", "WilcoxonResult",
    "ManovaTest", "ManovaResult", "LdaResult", "NpManovaTest", "NpPermutation", "NpManovaResult",
    "GroupSummary", "SurveyItemResult", "SurveyStats", "METRICS", "CONDITIONS",
    "PARTICIPANT_COLUMNS", "MANOVA_DVS", "LDA_DVS", "NP_MANOVA_DVS",
]
