"""The input watchdog: a stalled or NaN input stream puts motor and tactor at zero at once.

Each tick the loop tells the watchdog, per input stream, when samples last arrived and whether the
samples of this tick were all finite. A stream is **healthy** when it has delivered at least one
sample, its last sample arrived no longer than ``stall_s`` ago and this tick's samples (if any)
are finite. While any stream is unhealthy the loop sends zero commands (``fault = 1``) and does
not step the controller; the watchdog reports each change (stall, NaN, resume) once, so the loop
can push a marker and write a log line naming the stream.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Watchdog", "WatchdogEvent"]


@dataclass(frozen=True)
class WatchdogEvent:
    stream: str          # the LSL stream name
    kind: str            # "stall", "nan", "resume", "first" (first sample after the start)
    silent_s: float      # how long the stream had been silent (stall/resume), else nan

    @property
    def marker(self) -> str:
        return f"watchdog_{self.kind} {self.stream}"

    def message(self) -> str:
        if self.kind == "stall":
            return (f"watchdog: input stream {self.stream!r} stalled (no sample for "
                    f"{self.silent_s * 1e3:.1f} ms): motor and tactor at zero")
        if self.kind == "nan":
            return f"watchdog: input stream {self.stream!r} sent NaN: motor and tactor at zero"
        if self.kind == "first":
            return f"watchdog: first sample of {self.stream!r}"
        return f"watchdog: input stream {self.stream!r} is back: control resumes"


class Watchdog:
    def __init__(self, streams: list[str], stall_s: float) -> None:
        self.stall_s = stall_s
        self.streams = list(streams)
        self._state = {s: "waiting" for s in self.streams}   # "ok", "stall", "nan", "waiting"
        self.faults = 0  # number of transitions into a fault

    def check(self, now: float, last_arrival: dict[str, float],
              nan: dict[str, bool]) -> tuple[bool, list[WatchdogEvent]]:
        """(healthy, events) for this tick."""
        events: list[WatchdogEvent] = []
        healthy = True
        for s in self.streams:
            arrival = last_arrival[s]
            silent = now - arrival
            if not math.isfinite(arrival):
                state = "waiting"
            elif silent > self.stall_s:
                state = "stall"
            elif nan.get(s, False):
                state = "nan"
            else:
                state = "ok"
            old = self._state[s]
            if state != old:
                if state == "ok":
                    events.append(WatchdogEvent(s, "first" if old == "waiting" else "resume",
                                                silent))
                elif state != "waiting":
                    self.faults += 1
                    events.append(WatchdogEvent(s, state, silent))
                self._state[s] = state
            healthy = healthy and state == "ok"
        return healthy, events

    @property
    def state(self) -> dict[str, str]:
        return dict(self._state)
