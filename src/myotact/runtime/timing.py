"""Timing of the real-time loop: late ticks, jitter, input-to-command latency.

Definitions (docs/runtime.md):

- tick k is scheduled on the grid ``D_k = t0 + k·dt`` of the monotonic clock (never drifting);
- it opens at ``D_k − early_s``; its **wake lateness** is ``start_k − (D_k − early_s)``;
- its **answer lateness** is ``answer_k − (D_k + dt)``: how long after the end of its period the
  command left (the loop answers inside ``[D_k − early_s, D_k + dt)`` as soon as the inputs
  arrived);
- a tick is **late** when either exceeds ``late_s`` (1 ms); a tick the loop had to skip (it fell
  more than a whole period behind) is **missed** and counts as late;
- **input age** is ``answer_k − timestamp of the newest input sample`` it answers (same clock on
  one machine: the internal part of the input-to-command latency);
- **jitter** is the standard deviation of the intervals between consecutive answers.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["TimingStats", "TimingSummary"]


@dataclass(frozen=True)
class TimingSummary:
    ticks: int
    late_ticks: int
    missed_ticks: int
    late_fraction: float
    wake_late_p99_s: float
    wake_late_max_s: float
    answer_late_max_s: float
    jitter_s: float
    interval_p99_dev_s: float
    input_age_p50_s: float
    input_age_p99_s: float
    input_age_max_s: float
    fault_ticks: int

    def as_attrs(self, prefix: str = "timing_") -> dict[str, float]:
        return {prefix + k: (float(v) if isinstance(v, float) else int(v))
                for k, v in asdict(self).items()}

    def line(self) -> str:
        us = 1e6
        return (f"{self.ticks} ticks, late {self.late_ticks} ({100 * self.late_fraction:.3f} %), "
                f"missed {self.missed_ticks}, wake p99 {self.wake_late_p99_s * us:.0f} µs, "
                f"jitter {self.jitter_s * us:.0f} µs, input age p50 "
                f"{self.input_age_p50_s * us:.0f} µs p99 {self.input_age_p99_s * us:.0f} µs, "
                f"faults {self.fault_ticks}")


class TimingStats:
    """Per-tick timing, kept in preallocated arrays (grown by doubling)."""

    def __init__(self, dt: float, late_s: float, capacity: int = 65536) -> None:
        self.dt = dt
        self.late_s = late_s
        self._wake = np.empty(capacity)
        self._answer = np.empty(capacity)      # answer time − D_k
        self._age = np.empty(capacity)
        self._abs = np.empty(capacity)         # absolute answer time
        self._fault = np.zeros(capacity, dtype=bool)
        self.n = 0
        self.missed = 0

    def add(self, deadline: float, opens: float, start: float, answer: float, newest_ts: float,
            fault: bool) -> None:
        i = self.n
        if i == self._wake.size:
            self._grow()
        self._wake[i] = start - opens
        self._answer[i] = answer - deadline
        self._age[i] = answer - newest_ts
        self._abs[i] = answer
        self._fault[i] = fault
        self.n = i + 1

    def add_missed(self, n: int) -> None:
        self.missed += n

    def _grow(self) -> None:
        for name in ("_wake", "_answer", "_age", "_abs", "_fault"):
            a = getattr(self, name)
            b = np.zeros(a.size * 2, dtype=a.dtype)
            b[:a.size] = a
            setattr(self, name, b)

    def arrays(self, since: int = 0) -> dict[str, np.ndarray]:
        s = slice(since, self.n)
        return {"wake_late_s": self._wake[s].copy(), "answer_s": self._answer[s].copy(),
                "input_age_s": self._age[s].copy(), "fault": self._fault[s].copy()}

    def summary(self, since: int = 0, missed: int | None = None) -> TimingSummary:
        s = slice(since, self.n)
        wake, ans, age, fault = self._wake[s], self._answer[s], self._age[s], self._fault[s]
        absn = self._abs[s]
        missed = self.missed if missed is None else missed
        n = wake.size
        late = int(np.count_nonzero((wake > self.late_s) | (ans - self.dt > self.late_s)))
        total = n + missed
        good_age = age[~fault & np.isfinite(age)]
        iv = np.diff(absn)

        def pct(a: np.ndarray, q: float) -> float:
            return float(np.percentile(a, q)) if a.size else math.nan

        return TimingSummary(
            ticks=n, late_ticks=late + missed, missed_ticks=missed,
            late_fraction=(late + missed) / total if total else 0.0,
            wake_late_p99_s=pct(wake, 99), wake_late_max_s=float(wake.max()) if n else math.nan,
            answer_late_max_s=float((ans - self.dt).max()) if n else math.nan,
            jitter_s=float(iv.std()) if iv.size > 1 else math.nan,
            interval_p99_dev_s=pct(np.abs(iv - self.dt), 99),
            input_age_p50_s=pct(good_age, 50), input_age_p99_s=pct(good_age, 99),
            input_age_max_s=float(good_age.max()) if good_age.size else math.nan,
            fault_ticks=int(np.count_nonzero(fault)))
