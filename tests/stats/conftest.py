from pathlib import Path

import pytest

R_DIR = Path(__file__).resolve().parents[1] / "r"
FIXTURES = R_DIR / "fixtures"
EXPECTED = R_DIR / "expected"
EXAMPLE_CSV = FIXTURES / "example_study.csv"      # copy of /work/shared/reference/example_study.csv


@pytest.fixture(scope="session")
def example_df():
    from myotact.stats import read_participants

    return read_participants(EXAMPLE_CSV)
