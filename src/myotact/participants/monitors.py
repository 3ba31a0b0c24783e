"""Monitors of a hand that does not obey (myotact.participants.policy): twitches of the open
hand, drift (fingers moving without intent), and commands the hand does not answer. Each sees
only what a person hears of the motor and knows of their own intent."""
from __future__ import annotations

import math
from enum import IntEnum

__all__ = ["TwitchMonitor", "DriftMonitor", "EffortMonitor"]


class TwitchMonitor:
    """The open hand heard closing although no closing is intended (with the reflexes a bump
    of the thumb pad is answered by a closing pulse; or drift): after a reaction time, open it
    again for ``reopen_s`` (the opening command also disarms the slip detector). A second twitch
    within ``twitch_again_s`` of the last reopening is the hand's own: re-zero."""

    def __init__(self, p, reaction_s: float):
        self.p, self.reaction = p, reaction_s
        self.twitch_t = -1.0
        self.reopen_until = -math.inf
        self.reopen_cap = -math.inf

    def update(self, t: float, open_phase: bool, open_idle: bool, speed: float,
               opening_heard: bool, open_for: float, events: list, phase: IntEnum,
               touched_t: float = -math.inf) -> tuple[bool, bool, bool]:
        """Returns (reopen now, a twitch answered now, it is a twitch again: re-zero).
        ``phase``: the participant's phase, named in the event (only when there is one);
        ``touched_t``: when a touch was last perceived — a twitch that began within a reaction
        time of it is put down to the touch (a bump answered by the reflex), not to drift."""
        if open_idle and speed > self.p.twitch_speed_m_s and self.twitch_t < 0:
            self.twitch_t = t
        elif not open_idle and self.reopen_until <= t:
            self.twitch_t = -1.0
        again = answered = False
        if self.twitch_t >= 0 and t - self.twitch_t >= self.reaction:
            answered = True
            again = (t - self.reopen_until < self.p.twitch_again_s
                     and self.twitch_t - touched_t > self.reaction)
            events.append((t, "twitch", f"{phase.name}: hand closing by itself, opened"))
            self.twitch_t = -1.0
            self.reopen_until = t + self.p.reopen_s
            self.reopen_cap = t + self.p.reopen_max_s
        if (open_phase and self.reopen_until <= t < self.reopen_cap and open_for > 0
                and not opening_heard):
            self.reopen_until = t + self.p.period_s    # not heard opening yet: keep opening
        return self.reopen_until > t and open_phase, answered, again

    @property
    def answering(self) -> bool:
        return self.twitch_t >= 0

    def reopening(self, t: float) -> bool:
        return self.reopen_until > t


class DriftMonitor:
    """Fingers heard moving while nothing is intended: for ``misbehave_s``, or by
    ``unintended_travel_m`` of finger travel while the open hand is at rest."""

    def __init__(self, p):
        self.p = p
        self.misbehave_s = 0.0
        self.unintended_m = 0.0

    def update(self, dt: float, idle: bool, at_rest_open: bool, speed: float) -> None:
        p = self.p
        if idle and abs(speed) > p.drift_speed_m_s:
            self.misbehave_s += dt
        else:
            self.misbehave_s = max(0.0, self.misbehave_s - p.misbehave_decay * dt)
        if idle and at_rest_open:
            self.unintended_m += abs(speed) * dt
        else:
            self.unintended_m = max(0.0, self.unintended_m - p.unintended_decay_m_s * dt)

    def moving(self, answering: bool) -> bool:
        return (self.misbehave_s > self.p.misbehave_s
                or (self.unintended_m > self.p.unintended_travel_m and not answering))

    def reset(self) -> None:
        self.misbehave_s = self.unintended_m = 0.0


class EffortMonitor:
    """A hand that does not answer the intended command: after ``effort_wait_s`` without the
    fingers heard moving the person squeezes (or opens) harder, up to a maximal contraction over
    ``effort_rise_s``; still unanswered ``misbehave_s`` later it is stuck (re-zero)."""

    def __init__(self, p):
        self.p = p
        self.open_for = 0.0          # time of the current intended opening
        self.opened_m = 0.0          # finger travel (opening) heard during it
        self.silent_for = 0.0        # the motor silent although one closes
        self.effort_f = 0.0
        self.effort_x = 0.0

    def _ramp(self, unanswered_s: float) -> float:
        return min(1.0, max(0.0, (unanswered_s - self.p.effort_wait_s) / self.p.effort_rise_s))

    @property
    def full_s(self) -> float:
        return self.p.effort_wait_s + self.p.effort_rise_s + self.p.misbehave_s

    def update(self, dt: float, opening: bool, closing: bool, silent_closing: bool,
               closed_m: float, speed: float) -> tuple[bool, bool]:
        """Returns (keep opening, stuck)."""
        if opening:
            self.open_for += dt
            self.opened_m += max(0.0, -speed) * dt
        else:
            self.open_for = self.opened_m = 0.0
        self.silent_for = self.silent_for + dt if silent_closing else 0.0
        self.effort_f = max(self.effort_f, self._ramp(self.silent_for)) if closing else 0.0
        p = self.p
        grace = p.opening_grace_s
        unanswered = opening and closed_m >= p.effort_closed_m and self.opened_m < p.opening_heard_m
        if unanswered:
            self.effort_x = max(self.effort_x, self._ramp(self.open_for - grace + p.effort_wait_s))
        elif not opening:
            self.effort_x = 0.0
        full = self.full_s
        keep = unanswered and self.open_for < full + grace
        stuck_open = unanswered and self.open_for > full - p.effort_wait_s + grace
        return keep, (stuck_open, self.silent_for > full)

    @property
    def opening_heard(self) -> bool:
        return self.opened_m >= self.p.opening_heard_m
