"""Offline replay: the controller run tick by tick on recorded signals (SYSTEM.md §9).

Input CSV columns: ``t``, then ``emg_flexor, emg_extensor`` (config ``emg.envelope = true``) or
``env_flexor, env_extensor`` (``emg.envelope = false``), then ``pressure, contact_raw``. Columns
are found by name (order free, extra columns ignored). One row per 1 ms tick; ``t`` in seconds,
strictly increasing, each step within ``RATE_TOLERANCE_S`` of 1 ms. An empty cell or ``nan`` is a
missing sample (the controller goes to its safe state for that tick and flags ``fault``); any
other non-numeric cell is an error. Every error is a :class:`ReplayError` naming the file, line
and column.

Output CSV columns: ``REPLAY_OUTPUT_COLUMNS``, ``contact_side`` written as none/palmar/dorsal.

With the envelope on, :func:`replay_arrays` computes the envelope stage block-wise with
``scipy.signal.sosfilt`` (same recursion, same state, same numbers as the per-tick filter —
tested) and runs the rest of the controller tick by tick; the output is identical to
``Controller.step`` on the raw frames.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from myotact.config import Condition, Config
from myotact.control.controller import Controller
from myotact.control.envelope import EnvelopeFilter
from myotact.control.pressure import INPUT_LIMIT_V, hold_last_good
from myotact.signals import (REPLAY_OUTPUT_COLUMNS, TICK_S, CommandFrame, ContactSide,
                             SensorFrame)

__all__ = ["ReplayError", "ReplayData", "ReplayDevice", "input_columns", "read_replay_csv",
           "write_replay_csv", "replay_arrays", "iter_replay", "replay_file", "ReplaySummary", "example_signals",
           "RATE_TOLERANCE_S"]

#: Largest accepted deviation of a row's time step from the 1 ms tick, s.
RATE_TOLERANCE_S = 0.25 * TICK_S

_LABELS = {int(s): s.label for s in ContactSide}


class ReplayError(ValueError):
    """A replay input is malformed; the message names the file, line and column."""


def input_columns(config: Config) -> tuple[str, ...]:
    """The input columns the config asks for."""
    emg = ("emg_flexor", "emg_extensor") if config.emg.envelope else ("env_flexor", "env_extensor")
    return ("t", *emg, "pressure", "contact_raw")


@dataclass(frozen=True)
class ReplayData:
    """The input signals, one sample per tick (columns in :func:`input_columns` order)."""

    t: np.ndarray
    emg_flexor: np.ndarray      # raw sEMG, or envelopes when the config's envelope is off
    emg_extensor: np.ndarray
    pressure: np.ndarray
    contact_raw: np.ndarray

    def __len__(self) -> int:
        return int(self.t.size)


def _cell(text: str, where: str) -> float:
    s = text.strip()
    if not s or s.lower() == "nan":
        return math.nan
    try:
        return float(s)
    except ValueError:
        raise ReplayError(f"{where}: {text!r} is not a number") from None


def read_replay_csv(path: str | Path, config: Config | None = None) -> ReplayData:
    """Read and validate a replay input CSV; raises :class:`ReplayError`."""
    cfg = config or Config.default()
    path = Path(path)
    cols = input_columns(cfg)
    try:
        fh = open(path, newline="", encoding="utf-8-sig")
    except OSError as exc:
        raise ReplayError(f"{path}: cannot open ({exc.strerror})") from None
    with fh:
        reader = csv.reader(fh)
        try:
            header = next(reader)
        except StopIteration:
            raise ReplayError(f"{path}: empty file; expected a header line with columns "
                              f"{', '.join(cols)}") from None
        except csv.Error as exc:
            raise ReplayError(f"{path} line 1: {exc}") from None
        names = [h.strip() for h in header]
        idx = []
        for c in cols:
            if c not in names:
                other = ("env_" if c.startswith("emg_") else "emg_") + c[4:] \
                    if c[:4] in ("emg_", "env_") else None
                hint = ""
                if other and other in names:
                    hint = (f" (found {other!r}: set emg.envelope = "
                            f"{'true' if other.startswith('emg_') else 'false'} in the config)")
                raise ReplayError(f"{path} line 1: missing column {c!r}{hint}; expected columns "
                                  f"{', '.join(cols)}")
            idx.append(names.index(c))
        width = len(names)
        rows: list[list[float]] = []
        append = rows.append
        i0, i1, i2, i3, i4 = idx
        try:
            for row in reader:
                if not row:
                    continue
                if len(row) != width:
                    raise ReplayError(f"{path} line {reader.line_num}: {len(row)} cells, expected "
                                      f"{width} (as in the header)")
                try:
                    append([float(row[i0]), float(row[i1]), float(row[i2]), float(row[i3]),
                            float(row[i4])])
                except ValueError:
                    append([_cell(row[i], f"{path} line {reader.line_num}, column {c!r}")
                            for i, c in zip(idx, cols)])
        except csv.Error as exc:
            raise ReplayError(f"{path} line {reader.line_num}: {exc}") from None
    if not rows:
        raise ReplayError(f"{path}: no data rows after the header")
    a = np.asarray(rows, dtype=float)
    t = a[:, 0]
    # line numbers of the data rows (blank lines skipped): recompute only on error
    bad_t = np.flatnonzero(~np.isfinite(t))
    if bad_t.size:
        lines = _data_lines(path)
        j = int(bad_t[0])
        raise ReplayError(f"{path} line {lines[j]}, column 't': {t[j]!r}: expected a finite time "
                          "in seconds")
    if t.size > 1:
        dt = np.diff(t)
        nonmono = np.flatnonzero(dt <= 0.0)
        if nonmono.size:
            lines = _data_lines(path)
            j = int(nonmono[0]) + 1
            raise ReplayError(f"{path} line {lines[j]}, column 't': t = {t[j]!r} s is not after "
                              f"the previous row's t = {t[j - 1]!r} s; expected strictly "
                              "increasing times")
        off = np.flatnonzero(np.abs(dt - TICK_S) > RATE_TOLERANCE_S)
        if off.size:
            lines = _data_lines(path)
            j = int(off[0]) + 1
            raise ReplayError(f"{path} line {lines[j]}, column 't': step {dt[j - 1]:.6g} s from "
                              f"the previous row; expected {TICK_S} s (1 kHz) "
                              f"± {RATE_TOLERANCE_S:g} s — resample the recording to 1 kHz")
    return ReplayData(t.copy(), a[:, 1].copy(), a[:, 2].copy(), a[:, 3].copy(), a[:, 4].copy())


def _data_lines(path: Path) -> list[int]:
    out = []
    with open(path, newline="", encoding="utf-8-sig") as fh:
        reader = csv.reader(fh)
        next(reader)
        for row in reader:
            if row:
                out.append(reader.line_num)
    return out


def iter_replay(data: ReplayData, config: Config | None = None,
                condition: str | Condition = "standard"):
    """Yield the command frame of each tick of the controller run on ``data``."""
    cfg = config or Config.default()
    t = data.t
    ef, ex = data.emg_flexor, data.emg_extensor
    if cfg.emg.envelope:
        # Envelope stage block-wise (identical numbers); a NaN raw sample is held at the last
        # good one inside the filter, as the per-tick path does, and stays NaN for the
        # controller so that the tick is still a fault tick.
        raw = np.column_stack([hold_last_good(ef), hold_last_good(ex)])
        env = EnvelopeFilter(cfg).process(raw)
        with np.errstate(invalid="ignore"):
            env[~(np.abs(ef) < INPUT_LIMIT_V), 0] = np.nan
            env[~(np.abs(ex) < INPUT_LIMIT_V), 1] = np.nan
        ef, ex = env[:, 0], env[:, 1]
        cfg = cfg.replace(emg={"envelope": False})
    step = Controller(cfg, condition).step
    for a, b, c, d, e in zip(t.tolist(), ef.tolist(), ex.tolist(), data.pressure.tolist(),
                             data.contact_raw.tolist()):
        yield step(SensorFrame(a, b, c, d, e))


def replay_arrays(data: ReplayData, config: Config | None = None,
                  condition: str | Condition = "standard") -> list[CommandFrame]:
    """The command frames of the controller run tick by tick on ``data``."""
    return list(iter_replay(data, config, condition))


def _row(c: CommandFrame, labels=_LABELS) -> str:
    return (f"{c.t!r},{c.s_flexor!r},{c.s_extensor!r},{c.u_close!r},{c.u_open!r},{c.motor!r},"
            f"{labels[c.contact_side]},{c.contact_x!r},{c.tactor_amp!r},{c.tactor_hz!r},"
            f"{c.tactor_env!r},{c.fast_slip},{c.slow_slip}\n")


def write_replay_csv(path: str | Path, frames) -> None:
    """Write command frames (any iterable) as the replay output CSV (``REPLAY_OUTPUT_COLUMNS``)."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(",".join(REPLAY_OUTPUT_COLUMNS) + "\n")
        fh.writelines(map(_row, frames))


@dataclass(frozen=True)
class ReplaySummary:
    ticks: int
    fast_slips: int
    slow_slips: int
    faults: int


def replay_file(input_path: str | Path, output_path: str | Path, config: Config | None = None,
                condition: str | Condition = "standard") -> ReplaySummary:
    """Read, replay and write, streaming (no list of frames is kept); returns the counts."""
    data = read_replay_csv(input_path, config)
    counts = [0, 0, 0, 0]

    def counted(frames):
        for c in frames:
            counts[0] += 1
            counts[1] += c.fast_slip
            counts[2] += c.slow_slip
            counts[3] += c.fault
            yield c

    write_replay_csv(output_path, counted(iter_replay(data, config, condition)))
    return ReplaySummary(*counts)


class ReplayDevice:
    """A :class:`~myotact.devices.base.Device` that plays recorded signals, one row per tick.

    ``read()`` returns the next frame (``StopIteration`` after the last); ``write`` collects the
    commands in ``commands``.
    """

    realtime = False

    def __init__(self, data: ReplayData):
        self.data = data
        self._rows = list(zip(data.t.tolist(), data.emg_flexor.tolist(),
                              data.emg_extensor.tolist(), data.pressure.tolist(),
                              data.contact_raw.tolist()))
        self._i = 0
        self.commands: list[CommandFrame] = []

    @classmethod
    def from_csv(cls, path: str | Path, config: Config | None = None) -> "ReplayDevice":
        return cls(read_replay_csv(path, config))

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def exhausted(self) -> bool:
        return self._i >= len(self._rows)

    def read(self) -> SensorFrame:
        if self._i >= len(self._rows):
            raise StopIteration("replay: no more recorded samples")
        row = self._rows[self._i]
        self._i += 1
        return SensorFrame(*row)

    def write(self, command: CommandFrame) -> None:
        self.commands.append(command)

    def close(self) -> None:
        self._i = len(self._rows)


def example_signals(duration_s: float = 8.0, seed: int = 0) -> ReplayData:
    """A synthetic recording of one grasp, raw sEMG at 1 kHz, for trying ``myotact replay``.

    Rest with a brief dorsal touch (s = 0.8); a flexion burst closes the hand; a palmar contact
    near the fingertip (s = 0.42); the pressure
    rises past the grasp threshold; a fast slip (the pressure drops by half in 15 ms) and a slow
    one (the force sags by 60 % over 0.8 s); an extension burst opens the hand and the pressure falls to 0.
    sEMG: Gaussian noise band-limited to 20–450 Hz, its amplitude following the activation,
    with 5 % flexor↔extensor crosstalk. Deterministic for a seed.
    """
    import scipy.signal

    rng = np.random.default_rng(seed)
    n = int(round(duration_s / TICK_S))
    t = np.arange(n) * TICK_S
    frac = t / duration_s

    def bump(a, b, rise=0.02):
        return np.clip((frac - a) / rise, 0, 1) * np.clip((b - frac) / rise, 0, 1)

    act_f = 0.15 + 0.9 * bump(0.10, 0.30) + 0.3 * bump(0.30, 0.75)
    act_x = 0.10 + 1.0 * bump(0.80, 0.92)
    sos = scipy.signal.butter(4, [20, 450], "bandpass", fs=1000, output="sos")
    noise = scipy.signal.sosfilt(sos, rng.standard_normal((2, n)), axis=1)
    noise /= noise.std(axis=1, keepdims=True)
    emg_f = 1.2 * (act_f + 0.05 * act_x) * noise[0]
    emg_x = 1.2 * (act_x + 0.05 * act_f) * noise[1]

    force_n = 8.0 * np.clip((frac - 0.25) / 0.08, 0, 1) * (frac < 0.85)
    force_n = np.where((frac > 0.45) & (frac < 0.85), force_n * 0.55, force_n)  # fast slip
    force_n = np.where((frac > 0.60) & (frac < 0.85),
                       force_n * (1.0 - 0.6 * np.clip((frac - 0.60) / 0.10, 0, 1)), force_n)
    force_n = scipy.signal.sosfilt(scipy.signal.butter(2, 40, fs=1000, output="sos"), force_n)
    r_s = np.minimum(1e6, 1e4 / np.maximum(force_n, 1e-9))          # agreed divider curve
    pressure = 5.0 * 1e3 / (1e3 + r_s) + rng.normal(0, 0.003, n)

    contact = np.where((frac > 0.22) & (frac < 0.88), 0.5 + 4.0 * 0.42, 0.0)   # palmar, s=0.42
    contact = np.where((frac > 0.05) & (frac < 0.09), 0.5 + 4.0 * 0.8, contact)  # dorsal touch
    contact = contact + rng.normal(0, 0.005, n)
    return ReplayData(t, emg_f, emg_x, pressure, contact)


def write_input_csv(path: str | Path, data: ReplayData, config: Config | None = None,
                    fmt: str = "%.6g") -> None:
    """Write signals as a replay input CSV (the columns :func:`input_columns` names)."""
    cols = input_columns(config or Config.default())
    a = np.column_stack([data.t, data.emg_flexor, data.emg_extensor, data.pressure,
                         data.contact_raw])
    np.savetxt(path, a, delimiter=",", header=",".join(cols), comments="",
               fmt=["%.3f"] + [fmt] * 4)


#: The bundled example recording (raw sEMG; default config), made by
#: ``scripts/make_example_recording.py``.
EXAMPLE = Path(__file__).resolve().parent.parent / "data" / "example_replay.csv"
