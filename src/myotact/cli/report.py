"""``myotact report DIR``: (re)build the report of a study folder."""
from __future__ import annotations

import click


@click.command(name="report")
@click.argument("study_dir", type=click.Path(file_okay=False, path_type=str))
def report(study_dir: str) -> None:
    """(Re)build report.html and figures/*.png of the study folder STUDY_DIR."""
    from myotact.report import ReportError, build_report

    try:
        out = build_report(study_dir)
    except ReportError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(str(out))
