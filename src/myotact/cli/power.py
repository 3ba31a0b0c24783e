"""``myotact power``: power analysis by simulating many studies on Dask (SYSTEM.md §11)."""
from __future__ import annotations

from pathlib import Path

import click


@click.command(name="power")
@click.option("--participants", default="8,12,16,24,32", show_default=True,
              help="Total participant counts N (both groups), comma-separated.")
@click.option("--trials", type=int, default=20, show_default=True,
              help="Trials per participant.")
@click.option("--studies", type=int, default=100, show_default=True,
              help="Simulated studies K per N (seeds S … S+K−1).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed S of study 0 (0 … 2**63−1).")
@click.option("--conditions", default="standard,tactile", show_default=True,
              help="The two groups' conditions (SYSTEM.md §3.7), comma-separated.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="An existing Dask cluster, tcp://HOST:PORT (its workers must see --out); "
                   "default: a local cluster, one worker process per core.")
@click.option("--workers", type=int, default=None,
              help="Worker processes of the local cluster (default: all cores; 1: the "
                   "sessions in this process, no cluster).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("myotact-power"), show_default=True,
              help="Output folder (resumed if it holds an interrupted sweep).")
@click.option("--config", "config_path", type=click.Path(dir_okay=False, exists=True,
                                                         path_type=Path),
              default=None, help="TOML config file (default: the built-in defaults).")
@click.option("--keep-sessions", is_flag=True,
              help="Keep each study's sessions/*.h5 (about 70 MB per 20-trial session).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def power(participants: str, trials: int, studies: int, seed: int, conditions: str,
          scheduler: str | None, workers: int | None, out_dir: Path, config_path: Path | None,
          keep_sessions: bool, quiet: bool) -> None:
    """K simulated studies per participant count N → studies.csv, power.csv, power.png."""
    from myotact.cli._sessions import load_config, run_pipeline
    from myotact.pipelines.power import run_power

    cfg = load_config(config_path)
    table = run_pipeline(
        lambda console: run_power(out_dir, participants=participants, trials=trials,
                                  studies=studies, seed=seed, conditions=conditions,
                                  workers=workers, scheduler=scheduler, config=cfg,
                                  progress=not quiet, console=console,
                                  keep_sessions=keep_sessions),
        f"finished studies and sessions in {out_dir} are kept; the same command resumes the "
        "sweep")
    for n, g in table.groupby("participants", sort=True):
        cells = ", ".join(f"{r.test} {r.power:.2f} [{r.ci_low:.2f}, {r.ci_high:.2f}]"
                          for r in g.itertuples())
        click.echo(f"N = {n}: {cells}")
    click.echo(f"{out_dir}: power.csv, studies.csv, power.png")
