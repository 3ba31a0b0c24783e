"""``myotact config``: the default configuration as commented TOML."""
from __future__ import annotations

import click

from myotact.config import Config, ConfigError


@click.command(name="config")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="Print this file's full configuration (defaults filled in) instead.")
def config(config_path: str | None) -> None:
    """Print the default config as TOML, every key commented with unit and meaning."""
    try:
        cfg = Config.load(config_path) if config_path else Config.default()
    except ConfigError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(cfg.to_toml(comments=True), nl=False)
