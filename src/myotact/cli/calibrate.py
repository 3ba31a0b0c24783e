"""``myotact calibrate``: the sEMG calibration with a person over LSL (paper §II-B-1)."""
from __future__ import annotations

import sys
from pathlib import Path

import click

from myotact.cli.run import load_config, setup_logging


def _section_toml(section: dict[str, float]) -> str:
    lines = ["[calibration]"] + [f"{k} = {float(v)!r}" for k, v in section.items()]
    return "\n".join(lines) + "\n"


@click.command(name="calibrate")
@click.option("--config", "config_path", type=click.Path(dir_okay=False),
              help="TOML config (streams in [lsl]; window_s in [calibration]; "
                   "calibration_pause_s in [runtime]).")
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="Write the config with the new [calibration] section here (default: print "
                   "the section to stdout).")
@click.option("--yes", "-y", is_flag=True,
              help="Do not wait for Enter before each recording (scripts; implied without a "
                   "terminal).")
@click.option("--log-level", type=click.Choice(["debug", "info", "warning", "error"]),
              default="warning", show_default=True)
def calibrate(config_path, output, yes, log_level):
    """Record rest, flexion MVC and extension MVC (prompts, countdowns, live envelope levels)
    and compute the offsets and thresholds; refuses an impossible calibration, naming the
    channel and why."""
    log = setup_logging(log_level)
    cfg = load_config(config_path)
    from myotact.devices.lsl import LslDevice, LslError, configure_liblsl

    configure_liblsl(cfg.lsl)
    from myotact.control import CalibrationError, calibrate as compute
    from myotact.runtime.calibration import CalibrationAborted, record_calibration

    interactive = not yes and sys.stdin is not None and sys.stdin.isatty()

    def say(text: str) -> None:
        click.echo(text, err=True)

    def level(phase: str, remaining: float, ef: float, ex: float) -> None:
        if sys.stderr.isatty():
            click.echo(f"\r    {phase:<9} {remaining:4.1f} s   flexor {ef * 1e3:8.2f} mV   "
                       f"extensor {ex * 1e3:8.2f} mV ", err=True, nl=False)

    def confirm(prompt: str) -> None:
        click.prompt(f"  {prompt}", default="", show_default=False, err=True)

    try:
        dev = LslDevice(cfg, logger=log)
    except LslError as exc:
        raise click.ClickException(str(exc)) from None
    try:
        try:
            rec = record_calibration(cfg, dev, say=say, level=level,
                                     confirm=confirm if interactive else None)
            cal = compute(rec.rest, rec.flexion, rec.extension, cfg)
        except (CalibrationError, CalibrationAborted) as exc:
            dev.push_marker("calibration_failed")
            raise click.ClickException(f"calibration refused: {exc}") from None
        dev.push_marker("calibration_done")
    finally:
        dev.close()
    section = cal.as_config_section()
    say("calibration: " + ", ".join(f"{k} = {v:.6g} V" for k, v in section.items()))
    if output:
        new = cfg.replace(calibration=section)
        Path(output).write_text(new.to_toml(), encoding="utf-8")
        say(f"written to {output}")
    else:
        click.echo(_section_toml(section), nl=False)
