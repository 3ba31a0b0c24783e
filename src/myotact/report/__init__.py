"""myotact.report: the study report — the paper's figures and tables as a self-contained HTML.

``build_report(study_dir) -> Path`` reads a study folder (SYSTEM.md §9) and writes
``report.html`` and ``figures/*.png`` in it. See docs/report.md.
"""
from myotact.report.build import build_report
from myotact.report.study_folder import ReportError

__all__ = ["build_report", "ReportError"]
