"""The ``myotact`` command (also ``python -m myotact``).

Each subcommand lives in its own module of this package and is imported only when it is run,
so ``myotact config`` does not pay for MuJoCo or pylsl. Errors of the user's making are raised
as :class:`click.ClickException` (stderr, exit status 1) naming the file, line or key at fault.
"""
from __future__ import annotations

import importlib

import click

from myotact import __version__

# name -> (module, function, one-line help)
_COMMANDS: dict[str, tuple[str, str, str]] = {
    "study": ("myotact.cli.study", "study", "Run the simulated study and its report (main job)."),
    "stats": ("myotact.cli.stats", "stats", "The paper's statistics of a participants.csv as JSON."),
    "replay": ("myotact.cli.replay", "replay", "Run the controller offline on recorded signals."),
    "config": ("myotact.cli.config", "config", "Print the default config as commented TOML."),
    "report": ("myotact.cli.report", "report", "(Re)build the report of a study folder."),
    "run": ("myotact.cli.run", "run", "The real-time runtime over LSL."),
    "serve-bench": ("myotact.cli.serve_bench", "serve_bench", "Serve the bench as a live LSL device."),
    "calibrate": ("myotact.cli.calibrate", "calibrate", "Calibrate sEMG with a person over LSL."),
    "suggest-reflex": ("myotact.cli.suggest", "suggest_reflex",
                       "Suggest reflex thresholds from a recording."),
}


class _LazyGroup(click.Group):
    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(_COMMANDS)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in _COMMANDS:
            return None
        module, attr, _help = _COMMANDS[name]
        return getattr(importlib.import_module(module), attr)


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="myotact")
def main() -> None:
    """myotact: sensorimotor-inspired myoelectric prosthesis research."""
