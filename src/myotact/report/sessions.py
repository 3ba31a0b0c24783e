"""A small, lazy reader of session recordings (HDF5, SYSTEM.md §9) for the report.

Layout: ``/meta`` attributes (participant, condition, seed, software_version, config_toml,
created) and optional dataset ``/meta/model_xml``; ``/calibration`` attributes; ``/trials/NNN``
with attributes score, time_remaining, completed, duration_s and one dataset per signal, all as
long as ``t``.

The report reads only what it draws: trial attributes of every trial, the slip datasets of the
candidate trials, and the full signals of the one representative trial — a 60 s trial at 1 kHz
is a few MB per signal, so a whole study is never loaded.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from myotact.report.study_folder import ReportError


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _text(value[()])
    return str(value)


def _plain(value):
    """HDF5 attribute → plain Python (str, float, int, bool)."""
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.item() if value.shape == () else value.tolist()
    return value


@dataclass(frozen=True)
class TrialInfo:
    index: int
    name: str
    score: float
    time_remaining: float
    completed: bool
    duration_s: float


class SessionFile:
    """One ``sessions/<participant>.h5`` file, opened read-only for the life of the object."""

    def __init__(self, path: Path | str):
        self.path = Path(path)
        try:
            self._h5 = h5py.File(self.path, "r")
        except (OSError, ValueError) as exc:
            raise ReportError(f"{self.path}: not a readable HDF5 recording ({exc})") from None
        if "meta" not in self._h5:
            self.close()
            raise ReportError(f"{self.path}: no /meta group (expected the recording layout of "
                              "SYSTEM.md §9)")

    def close(self) -> None:
        self._h5.close()

    def __enter__(self) -> "SessionFile":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def meta(self) -> dict:
        return {k: _plain(v) for k, v in self._h5["meta"].attrs.items()}

    @property
    def condition(self) -> str:
        return str(self.meta.get("condition", ""))

    @property
    def participant(self) -> str:
        return str(self.meta.get("participant", self.path.stem))

    @property
    def model_xml(self) -> str | None:
        node = self._h5["meta"].get("model_xml")
        if node is None:
            return None
        return _text(node[()])

    @property
    def calibration(self) -> dict:
        grp = self._h5.get("calibration")
        return {} if grp is None else {k: _plain(v) for k, v in grp.attrs.items()}

    def trials(self) -> list[TrialInfo]:
        grp = self._h5.get("trials")
        if grp is None:
            return []
        out = []
        for name in sorted(grp.keys()):
            node = grp[name]
            if not isinstance(node, h5py.Group):
                continue
            a = node.attrs
            if "_committed" in a and not bool(_plain(a["_committed"])):
                continue  # a trial the writer did not finish (SessionWriter's marker)

            def num(key, default=np.nan):
                try:
                    return float(_plain(a[key])) if key in a else default
                except (TypeError, ValueError):
                    return default
            try:
                index = int(name)
            except ValueError:
                index = len(out)
            completed = a.get("completed", False)
            out.append(TrialInfo(index=index, name=name, score=num("score"),
                                 time_remaining=num("time_remaining"),
                                 completed=bool(_plain(completed)),
                                 duration_s=num("duration_s")))
        return out

    def signal_names(self, trial: TrialInfo) -> list[str]:
        return list(self._h5["trials"][trial.name].keys())

    def signals(self, trial: TrialInfo, names: tuple[str, ...] | list[str]) -> dict[str, np.ndarray]:
        """The named datasets of a trial that exist (absent names are left out).

        Raises :class:`ReportError` when ``t`` is missing or a dataset's length differs from it.
        """
        node = self._h5["trials"][trial.name]
        if "t" not in node:
            raise ReportError(f"{self.path}: /trials/{trial.name} has no 't' dataset")
        t = np.asarray(node["t"][()], dtype=float)
        out = {"t": t}
        for name in names:
            if name == "t" or name not in node:
                continue
            data = node[name][()]
            if data.dtype.kind in "SOU":
                data = np.asarray([_text(v) for v in np.ravel(data)])
            data = np.asarray(data)
            if data.shape[:1] != t.shape:
                raise ReportError(f"{self.path}: /trials/{trial.name}/{name} has {data.shape[0] if data.ndim else 0} "
                                  f"samples but t has {t.shape[0]}")
            out[name] = data
        return out
