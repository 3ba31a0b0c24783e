import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from make_study import make_study  # noqa: E402


@pytest.fixture(scope="session")
def built_study(tmp_path_factory):
    """One realistic study folder with its report built (shared by the read-only tests)."""
    from myotact.report import build_report
    root = make_study(tmp_path_factory.mktemp("study") / "study")
    html = build_report(root)
    return root, html


@pytest.fixture
def study(tmp_path):
    """A fresh study folder (with sessions) for tests that change it."""
    return make_study(tmp_path / "study")


@pytest.fixture
def tables_only(tmp_path):
    """A study folder with tables and stats but no recordings (fast: no traces, no render)."""
    root = make_study(tmp_path / "study", sessions={})
    (root / "sessions").rmdir()
    return root
