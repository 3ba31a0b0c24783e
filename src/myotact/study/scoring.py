"""Automatic scoring of a trial from the object's trajectory (paper §II-D-1, SYSTEM.md §6).

The score is the highest milestone reached:

* **1/3 — lifted out of the start bin**: the hand holds the object (``hand_open`` false) and
  either the object's lowest point is more than ``lift_margin_m`` above the start-bin rim, or
  its lowest point is outside the start-bin volume (horizontally outside the bin's footprint)
  and more than ``lift_margin_m`` above the table.
* **2/3 — moved to the vicinity of the end bin**: while carried (held, lowest point above the
  table by ``lift_margin_m``, and already lifted), the horizontal distance of the object's centre
  to the end-bin centre is below ``near_radius_m``.
* **1 — set down in the end bin and released**: the object's centre is (horizontally) inside the
  end bin's inner footprint (widened by ``footprint_tol_m``, default 0) and its lowest point is
  within ``floor_tol_m`` (2 mm) of the bin's floor — on the floor, not on the plate beside the
  bin 3 mm lower, nor on the rim — it rests (speed below ``rest_speed_m_per_s``) and the hand is open — all continuously for
  ``settle_s``, after 2/3 was reached (an object flung into the bin was not set down). The tick
  at which that holds is the success time: the experimenter's button, which
  ends the trial.

**Resting speed** (robust to motion-capture noise): the displacement of the object's mean position
over the last half of a ``rest_window_s`` window (0.1 s) from its mean position over the first
half, divided by the time between the two halves' mean sample times. A 1-tick difference of
positions with 0.5 mm SD of marker noise per axis at 1 kHz reads ≈ 1.2 m/s (60 × the 0.02 m/s
limit: never at rest); the window means read ≈ 3 mm/s rms for the same noise (50 samples per
half). The speed is exact for an object moving at constant velocity, works for motion capture at
any rate (held samples included), and lags the true speed by about ``rest_window_s / 2``. It is
kept only once 2/3 is reached (the only milestone that needs it); a dropped marker (NaN) or a
pause longer than the window empties it.

"Lowest point" is exact for a cylinder when the orientation ``object_quat`` (w, x, y, z) is given;
without it the conservative bound ``centre − half length`` (the cylinder upright) is used for the
lift criterion.

Time remaining (paper §II-D-1): ``limit − success time``, at least ``success_floor_s`` (0.1 s) for
a success right at the limit; 0 on failure.

One core: :class:`TrialScorer` runs online, per tick; :func:`score_trajectory` runs the same
scorer over a recorded trajectory, so both give the same result by construction. The compiled
trial loop (:mod:`myotact.study.fastloop`) runs the same arithmetic in the same order (its
distances are ``sqrt(dx·dx + dy·dy)`` here too, so both round alike).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ScoringGeometry", "ScoreResult", "TrialScorer", "score_trajectory", "time_remaining",
           "SCORE_LIFTED", "SCORE_NEAR", "SCORE_PLACED"]

SCORE_LIFTED = 1.0 / 3.0
SCORE_NEAR = 2.0 / 3.0
SCORE_PLACED = 1.0


@dataclass(frozen=True)
class ScoringGeometry:
    """Where the bins and the table are, and the object's size, in the world frame (m).

    Defaults are the dimensions of SYSTEM.md §4 / paper §II-D: start bin 3.8 × 3.8 × 7.6 cm,
    end bin 3.8 × 3.8 × 5.1 cm (inner sizes), centres 17.5 cm apart along +x, table top at z = 0,
    bins standing on the table; the cylinder 12 cm long, 2 cm in diameter, its long axis the
    object's local z. :meth:`from_bench` takes the numbers of the simulated scene instead.

    The tolerances are those of the ``[study]`` config section (:meth:`with_tolerances`).
    """

    table_z_m: float = 0.0
    start_center_m: tuple = (0.0, 0.0)
    start_inner_m: tuple = (0.038, 0.038, 0.076)   # x, y, depth
    start_floor_z_m: float = 0.0
    end_center_m: tuple = (0.175, 0.0)
    end_inner_m: tuple = (0.038, 0.038, 0.051)
    end_floor_z_m: float = 0.0
    object_length_m: float = 0.12
    object_radius_m: float = 0.01
    # tolerances ([study] config keys of the same names)
    lift_margin_m: float = 0.005
    near_radius_m: float = 0.06
    footprint_tol_m: float = 0.0
    floor_tol_m: float = 0.002
    rest_speed_m_per_s: float = 0.02
    settle_s: float = 0.2
    rest_window_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("start_center_m", "end_center_m"):
            v = getattr(self, name)
            if len(v) != 2:
                raise ValueError(f"ScoringGeometry.{name} = {v!r}: expected (x, y) in m")
        for name in ("start_inner_m", "end_inner_m"):
            v = getattr(self, name)
            if len(v) != 3 or min(v) <= 0:
                raise ValueError(f"ScoringGeometry.{name} = {v!r}: expected three positive "
                                 "sizes (x, y, depth) in m")
        if self.object_length_m <= 0 or self.object_radius_m <= 0:
            raise ValueError("ScoringGeometry: object length and radius must be positive, got "
                             f"{self.object_length_m!r}, {self.object_radius_m!r}")

    @property
    def start_rim_z_m(self) -> float:
        return self.start_floor_z_m + self.start_inner_m[2]

    @property
    def end_rim_z_m(self) -> float:
        return self.end_floor_z_m + self.end_inner_m[2]

    def with_tolerances(self, study_config) -> "ScoringGeometry":
        """A copy with the tolerances of a ``[study]`` config section (or a whole Config)."""
        sc = getattr(study_config, "study", study_config)
        import dataclasses
        return dataclasses.replace(
            self, lift_margin_m=sc.lift_margin_m, near_radius_m=sc.near_radius_m,
            footprint_tol_m=sc.footprint_tol_m, floor_tol_m=sc.floor_tol_m,
            rest_speed_m_per_s=sc.rest_speed_m_per_s,
            settle_s=sc.settle_s, rest_window_s=sc.rest_window_s)

    @classmethod
    def from_bench_geometry(cls, geo) -> "ScoringGeometry":
        """From the bench's nominal layout (:class:`myotact.bench.geometry.Geometry`): bins given
        by their bottom centre and *outer* size with walls ``bin_wall_m`` standing on the force
        plate, whose top (``plate_top_z``) is the surface the object can rest on near the bins."""
        w = float(geo.bin_wall_m)

        def inner(centre, size):
            c, sz = [float(v) for v in centre], [float(v) for v in size]
            return (c[0], c[1]), (sz[0] - 2 * w, sz[1] - 2 * w, sz[2] - w), c[2] + w

        sc, si, sf = inner(geo.start_bin_centre, geo.start_bin_size)
        ec, ei, ef = inner(geo.end_bin_centre, geo.end_bin_size)
        return cls(table_z_m=float(max(geo.table_top_z, geo.plate_top_z)),
                   start_center_m=sc, start_inner_m=si, start_floor_z_m=sf,
                   end_center_m=ec, end_inner_m=ei, end_floor_z_m=ef,
                   object_length_m=float(geo.object_length_m),
                   object_radius_m=0.5 * float(geo.object_diameter_m))

    @classmethod
    def from_bench(cls, bench, study_config=None) -> "ScoringGeometry":
        """The geometry of a bench's scene (its nominal layout ``bench.geometry``), with the
        ``[study]`` tolerances."""
        geo = cls.from_bench_geometry(bench.geometry)
        return geo.with_tolerances(study_config) if study_config is not None else geo


@dataclass(frozen=True)
class ScoreResult:
    """The outcome of one trial's scoring.

    ``milestone_times_s`` gives the trial time at which 1/3, 2/3 and 1 were first reached
    (``nan`` for a milestone not reached).
    """

    score: float
    success: bool
    success_time_s: float        # nan without success
    milestone_times_s: tuple = field(default=(math.nan, math.nan, math.nan))

    def time_remaining(self, limit_s: float = 60.0, floor_s: float = 0.1) -> float:
        return time_remaining(self.success_time_s if self.success else None, limit_s, floor_s)


def time_remaining(success_time_s: float | None, limit_s: float = 60.0,
                   floor_s: float = 0.1) -> float:
    """Paper §II-D-1: 0 on failure (``None``/nan); ``limit − t``, at least ``floor_s``, on success."""
    if success_time_s is None or not math.isfinite(success_time_s):
        return 0.0
    return max(float(limit_s) - float(success_time_s), float(floor_s))


def _axis_z(quat) -> float:
    """z component of the object's local z axis rotated by quat (w, x, y, z)."""
    w, x, y, z = quat
    n = w * w + x * x + y * y + z * z
    if not n > 0 or not math.isfinite(n):
        raise ValueError(f"object_quat {tuple(quat)!r}: expected a non-zero unit quaternion "
                         "(w, x, y, z)")
    return (1.0 - 2.0 * (x * x + y * y)) / n


class TrialScorer:
    """Online scorer: feed one tick at a time; the score only ever grows.

    ``update(t, object_pos, hand_open, object_quat=None) -> (score, success)``; ``success``
    becomes true in the tick of the experimenter's button (and stays true). ``t`` is the trial
    clock (s, from the trial's start). :attr:`result` gives the :class:`ScoreResult` so far.
    """

    __slots__ = ("geometry", "score", "success", "success_time_s", "_times", "_settle_since",
                 "_speed")

    def __init__(self, geometry: ScoringGeometry | None = None) -> None:
        self.geometry = geometry if geometry is not None else ScoringGeometry()
        self.reset()

    def reset(self) -> None:
        self.score = 0.0
        self.success = False
        self.success_time_s = math.nan
        self._times = [math.nan, math.nan, math.nan]
        self._speed = _WindowSpeed(self.geometry.rest_window_s)
        self._settle_since = math.nan

    @property
    def result(self) -> ScoreResult:
        return ScoreResult(self.score, self.success, self.success_time_s, tuple(self._times))

    def update(self, t: float, object_pos, hand_open: bool, object_quat=None) -> tuple[float, bool]:
        if self.success:
            return self.score, True
        g = self.geometry
        if hasattr(object_pos, "tolist"):          # numpy: one conversion, not three indexings
            object_pos = object_pos.tolist()
        x, y, z = float(object_pos[0]), float(object_pos[1]), float(object_pos[2])
        if object_quat is not None and hasattr(object_quat, "tolist"):
            object_quat = object_quat.tolist()
        t = float(t)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z) and math.isfinite(t)):
            # motion capture dropped the marker this tick: no milestone from it, no settling
            self._settle_since = math.nan
            self._speed.clear()
            return self.score, False
        half = 0.5 * g.object_length_m
        if object_quat is None:
            low_z = z - half
            bx, by = x, y
        else:
            az = _axis_z(object_quat)
            a = abs(az)
            low_z = z - a * half - g.object_radius_m * math.sqrt(max(0.0, 1.0 - a * a))
            # centre of the lower end face
            w, qx, qy, qz = object_quat
            n = w * w + qx * qx + qy * qy + qz * qz
            ax = 2.0 * (qx * qz + w * qy) / n
            ay = 2.0 * (qy * qz - w * qx) / n
            s = -half if az >= 0 else half
            bx, by = x + s * ax, y + s * ay
        held = not hand_open

        # 1/3: lifted out of the start bin
        if self.score < SCORE_LIFTED and held:
            sx, sy = g.start_center_m
            outside = (abs(bx - sx) > 0.5 * g.start_inner_m[0]
                       or abs(by - sy) > 0.5 * g.start_inner_m[1])
            if (low_z > g.start_rim_z_m + g.lift_margin_m
                    or (outside and low_z > g.table_z_m + g.lift_margin_m)):
                self.score = SCORE_LIFTED
                self._times[0] = t
        # 2/3: carried to the vicinity of the end bin
        ex, ey = g.end_center_m
        dx, dy = x - ex, y - ey
        if (self.score == SCORE_LIFTED and held and low_z > g.table_z_m + g.lift_margin_m
                and math.sqrt(dx * dx + dy * dy) < g.near_radius_m):
            self.score = SCORE_NEAR
            self._times[1] = t
        # 1: set down in the end bin, resting, released, for settle_s
        speed = self._speed.update(t, x, y, z) if self.score >= SCORE_NEAR else math.inf
        inside = (abs(x - ex) <= 0.5 * g.end_inner_m[0] + g.footprint_tol_m
                  and abs(y - ey) <= 0.5 * g.end_inner_m[1] + g.footprint_tol_m
                  and abs(low_z - g.end_floor_z_m) <= g.floor_tol_m)
        if self.score >= SCORE_NEAR and inside and hand_open and speed < g.rest_speed_m_per_s:
            if not math.isfinite(self._settle_since):
                self._settle_since = t
            if t - self._settle_since >= g.settle_s - 1e-9:
                self.score = SCORE_PLACED
                self.success = True
                self.success_time_s = t
                self._times[2] = t
        else:
            self._settle_since = math.nan
        return self.score, self.success


class _WindowSpeed:
    """Speed from window means (see the module's "Resting speed"): O(1) per sample."""

    __slots__ = ("half", "window", "_new", "_old", "_sn", "_so", "_last_t")

    def __init__(self, window_s: float) -> None:
        self.window = float(window_s)
        self.half = 0.5 * self.window
        self.clear()

    def clear(self) -> None:
        self._new: deque = deque()
        self._old: deque = deque()
        self._sn = [0.0, 0.0, 0.0, 0.0]          # sums of t, x, y, z over each half
        self._so = [0.0, 0.0, 0.0, 0.0]
        self._last_t = -math.inf

    def update(self, t: float, x: float, y: float, z: float) -> float:
        if not t > self._last_t or t - self._last_t > self.window:
            self.clear()                          # a pause or a reset: start again
        self._last_t = t
        new, old, sn, so = self._new, self._old, self._sn, self._so
        row = (t, x, y, z)
        new.append(row)
        sn[0] += t; sn[1] += x; sn[2] += y; sn[3] += z          # noqa: E702
        edge = t - self.half
        while new[0][0] <= edge:
            r = new.popleft()
            old.append(r)
            for i in range(4):
                sn[i] -= r[i]
                so[i] += r[i]
        edge -= self.half
        while old and old[0][0] <= edge:
            r = old.popleft()
            for i in range(4):
                so[i] -= r[i]
        if not old:
            return math.inf
        a, b = 1.0 / len(new), 1.0 / len(old)
        dt = sn[0] * a - so[0] * b
        if not dt > 0.0:
            return math.inf
        d1, d2, d3 = sn[1] * a - so[1] * b, sn[2] * a - so[2] * b, sn[3] * a - so[3] * b
        return math.sqrt(d1 * d1 + d2 * d2 + d3 * d3) / dt


def score_trajectory(t, object_pos, hand_open, geometry: ScoringGeometry | None = None, *,
                     object_quat=None) -> ScoreResult:
    """Score a recorded trial: ``t`` (n,) trial clock in s, ``object_pos`` (n, 3) m,
    ``hand_open`` (n,) bool, optional ``object_quat`` (n, 4) wxyz. Same rules as the online
    :class:`TrialScorer` (it is run over the rows); scoring stops at the success.
    """
    t = np.asarray(t, dtype=float)
    pos = np.asarray(object_pos, dtype=float)
    hand = np.asarray(hand_open).astype(bool)
    n = t.shape[0] if t.ndim == 1 else -1
    if t.ndim != 1:
        raise ValueError(f"t has shape {t.shape}: expected (n,)")
    if pos.shape != (n, 3):
        raise ValueError(f"object_pos has shape {pos.shape}: expected ({n}, 3), like t")
    if hand.shape != (n,):
        raise ValueError(f"hand_open has shape {hand.shape}: expected ({n},), like t")
    quat = None
    if object_quat is not None:
        quat = np.asarray(object_quat, dtype=float)
        if quat.shape != (n, 4):
            raise ValueError(f"object_quat has shape {quat.shape}: expected ({n}, 4), like t")
    if n > 1 and np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ValueError(f"t is not strictly increasing at index {k + 1} ({t[k]} then {t[k + 1]})")
    scorer = TrialScorer(geometry)
    tl, pl, hl = t.tolist(), pos.tolist(), hand.tolist()
    ql = quat.tolist() if quat is not None else None
    for i in range(n):
        _, done = scorer.update(tl[i], pl[i], hl[i], None if ql is None else ql[i])
        if done:
            break
    return scorer.result
