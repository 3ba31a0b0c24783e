"""``myotact study``: the simulated between-subjects study of the paper, its analysis and report."""
from __future__ import annotations

from pathlib import Path

import click


@click.command(name="study")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("myotact-study"), show_default=True,
              help="Study folder (resumed if it holds an interrupted run).")
@click.option("--participants", type=click.IntRange(min=2), default=None,
              help="Number of participants, even (default: [study] participants = 16).")
@click.option("--trials", type=click.IntRange(min=1), default=None,
              help="Trials per participant (default: [study] trials = 20).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the whole study (0 … 2**63−1).")
@click.option("--workers", type=click.IntRange(min=0), default=None,
              help="Worker processes of the local Dask cluster (default: [study] workers = 0, "
                   "all cores; 1: the sessions in this process, no cluster).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="An existing Dask cluster, tcp://HOST:PORT, instead of a local one (its "
                   "workers must see --out).")
@click.option("--conditions", default="standard,tactile", show_default=True,
              help="The groups' conditions, 1-4 names of SYSTEM.md §3.7, comma-separated.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False, exists=True,
                                                         path_type=Path),
              default=None, help="TOML config file (default: the built-in defaults).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.option("--no-report", is_flag=True,
              help="Skip report.html (build it later with `myotact report DIR`).")
def study(out_dir: Path, participants: int | None, trials: int | None, seed: int,
          workers: int | None, scheduler: str | None, conditions: str,
          config_path: Path | None, quiet: bool, no_report: bool) -> None:
    """Run the simulated study (default 16 participants × 20 trials), then stats and report."""
    from myotact.cli._paths import check_output_dir
    from myotact.cli._sessions import load_config, run_pipeline
    from myotact.pipelines.study import run_study

    check_output_dir(out_dir)           # before anything is created
    cfg = load_config(config_path)
    run = run_pipeline(
        lambda console: run_study(out_dir, participants=participants, trials=trials, seed=seed,
                                  workers=workers, scheduler=scheduler, conditions=conditions,
                                  config=cfg, progress=not quiet, console=console,
                                  report=not no_report),
        f"the finished sessions in {out_dir / 'sessions'} are kept; the same command resumes "
        "the study")
    ratio = run["simulated_s"] / run["wall_s"] if run["wall_s"] > 0 else float("nan")
    click.echo(f"{out_dir}: {run['participants']} participants × {run['trials']} trials, "
               f"{run['simulated_s']:.0f} simulated s in {run['wall_s']:.1f} s wall "
               f"({ratio:.1f}× real time, {run['workers']} workers)")
    html = out_dir / "report.html"
    if not no_report and html.exists():
        click.echo(f"report: {html}")
    else:
        click.echo(f"no report built; `myotact report {out_dir}` builds {html}")
