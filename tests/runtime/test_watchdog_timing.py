"""The watchdog's states and the timing statistics, without LSL."""
from __future__ import annotations

import math

import numpy as np
import pytest

from myotact.runtime.timing import TimingStats
from myotact.runtime.watchdog import Watchdog


def test_watchdog_waits_stalls_on_nan_and_resumes():
    wd = Watchdog(["a", "b"], stall_s=0.020)
    ok, ev = wd.check(0.0, {"a": -math.inf, "b": -math.inf}, {})
    assert not ok and ev == []                       # waiting for the first samples: no alarm
    ok, ev = wd.check(1.0, {"a": 1.0, "b": 1.0}, {})
    assert ok and {e.kind for e in ev} == {"first"}
    ok, ev = wd.check(1.0199, {"a": 1.0, "b": 1.0199}, {})
    assert ok and ev == []                           # silent just under stall_s: healthy
    ok, ev = wd.check(1.0201, {"a": 1.0, "b": 1.0201}, {})
    assert not ok and [(e.stream, e.kind) for e in ev] == [("a", "stall")]
    assert "'a' stalled" in ev[0].message() and ev[0].marker == "watchdog_stall a"
    ok, ev = wd.check(1.030, {"a": 1.030, "b": 1.030}, {"b": True})
    assert not ok and {(e.stream, e.kind) for e in ev} == {("a", "resume"), ("b", "nan")}
    ok, ev = wd.check(1.031, {"a": 1.031, "b": 1.031}, {"b": False})
    assert ok and [(e.stream, e.kind) for e in ev] == [("b", "resume")]
    assert wd.faults == 2


def test_timing_summary_counts_late_and_missed_ticks_and_latency():
    dt = 0.001
    ts = TimingStats(dt, late_s=0.001, capacity=4)   # grows past its capacity
    t0 = 100.0
    for k in range(10):
        d = t0 + k * dt
        opens = d - 0.0005
        late = 0.0025 if k == 5 else 0.0              # tick 5 answers 1.5 ms after its period
        ts.add(d, opens, opens + 1e-5, d + 0.0002 + late, d + 0.0002 + late - 0.0004, False)
    ts.add_missed(2)
    s = ts.summary()
    assert s.ticks == 10 and s.missed_ticks == 2
    assert s.late_ticks == 3                          # tick 5 and the two missed ones
    assert s.late_fraction == pytest.approx(3 / 12)
    assert s.input_age_p50_s == pytest.approx(0.0004)
    assert s.answer_late_max_s == pytest.approx(0.0002 + 0.0025 - dt)
    arr = ts.arrays()
    assert arr["answer_s"].shape == (10,)
    np.testing.assert_allclose(arr["wake_late_s"], 1e-5)
