"""The trial loop's ticks compiled: one numba call runs a whole policy period.

Between two decisions of the participant (every ``policy.period_s``, 10 ms by default) nothing in
the trial loop needs Python: per tick, the bench's sensor model (:func:`myotact.bench.fast.volts`),
the controller's tick (:class:`~myotact.control.fast.FastController`), the motor rules
(:func:`myotact.bench.fast.motor`), MuJoCo's own ``mj_step`` (called from compiled code through
the wheel's shared library, :func:`myotact.bench.fast.call_step`), the recording of every signal
and the :class:`~myotact.study.scoring.TrialScorer`'s update. :func:`run_ticks` runs them for up
to ``n`` ticks and stops early at the experimenter's button (success). Around the participant's
perception and decision, which stay in Python, two more calls per period: :func:`sense` reads
the percepts (the tactor window, the proprioception), :func:`run_period` sets the wrist target,
synthesises the period's sEMG and runs its ticks (:meth:`CompiledTicks.period`).

It is the same arithmetic in the same order as the Python loop of
:func:`myotact.study.trial.run_trial` with :class:`~myotact.control.Controller` and
``Bench(compiled=False)`` (the readable reference): tested trial by trial for identical
signals, events and scores in ``tests/study/test_fastloop.py``.

The scorer's state (``S``) and its window of positions (two ring buffers, the reference's two
deques) are arrays; :func:`scorer_arrays` builds them from a :class:`TrialScorer`'s geometry and
:func:`scorer_result` writes the outcome back into the scorer.
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import mujoco
import numpy as np
from numba import njit

from myotact.bench import fast as _bf
from myotact.control import fast as _cf
from myotact.participants import emg as _em
from myotact.signals import TICK_S
from myotact.study.scoring import SCORE_LIFTED, SCORE_NEAR, SCORE_PLACED, TrialScorer

__all__ = ["AVAILABLE", "REC_FIELDS", "CompiledTicks", "SensorTap", "run_ticks", "run_period",
           "sense", "scorer_arrays", "scorer_result", "tactor_window", "refresh_cache"]

#: the per-tick float records, rows of one (len(REC_FIELDS), n) array, in this order
REC_FIELDS = ("emg_flexor", "emg_extensor", "s_flexor", "s_extensor", "u_close", "u_open",
              "motor", "pressure", "contact_raw", "contact_x", "tactor_amp", "tactor_hz",
              "tactor_env")

#: the motor command's offset in the bench's kernel state (``Bench._K``)
MOTOR_K = _bf.MOTOR

#: True when MuJoCo's shared library was found (otherwise the trial loop runs in Python)
AVAILABLE = _bf.MJ_STEP_ADDRESS is not None

# scoring geometry (G) offsets: every sum the reference forms, formed once here the same way
(_SX, _SY, _SHX, _SHY, _LIFT_Z, _TABLE_LIFT, _EX, _EY, _NEAR_R, _EHX, _EHY, _EFLOOR, _FTOL,
 _REST, _SETTLE, _HALF, _RAD, _WIN, _HWIN) = range(19)
# scorer state (S) offsets
(_SCORE, _SUCC, _TSUCC, _T0, _T1, _T2, _SINCE, _SN, _SO, _LAST_T, _NH, _NL, _OH, _OL) = (
    0, 1, 2, 3, 4, 5, 6, 7, 11, 15, 16, 17, 18, 19)
_S_SIZE = 20


def scorer_arrays(scorer: TrialScorer, tick_s: float):
    """``(G, S, ring_new, ring_old)`` for :func:`run_ticks`, from a reset :class:`TrialScorer`.
    The rings hold a window half of positions at the trial's tick (and a margin)."""
    g = scorer.geometry
    G = np.array([
        g.start_center_m[0], g.start_center_m[1], 0.5 * g.start_inner_m[0],
        0.5 * g.start_inner_m[1], g.start_rim_z_m + g.lift_margin_m,
        g.table_z_m + g.lift_margin_m, g.end_center_m[0], g.end_center_m[1], g.near_radius_m,
        0.5 * g.end_inner_m[0] + g.footprint_tol_m, 0.5 * g.end_inner_m[1] + g.footprint_tol_m,
        g.end_floor_z_m, g.floor_tol_m, g.rest_speed_m_per_s, g.settle_s - 1e-9,
        0.5 * g.object_length_m, g.object_radius_m, float(g.rest_window_s),
        0.5 * float(g.rest_window_s)], dtype=float)
    S = np.zeros(_S_SIZE)
    S[_TSUCC] = S[_T0] = S[_T1] = S[_T2] = S[_SINCE] = math.nan
    S[_LAST_T] = -math.inf
    cap = int(math.ceil(G[_HWIN] / tick_s)) + 4
    return G, S, np.zeros((cap, 4)), np.zeros((cap, 4))


def scorer_result(scorer: TrialScorer, S: np.ndarray) -> None:
    """Write the compiled scorer's outcome (``S``) into ``scorer`` (its ``result`` then reads
    as the reference's would)."""
    scorer.score = float(S[_SCORE])
    scorer.success = bool(S[_SUCC])
    scorer.success_time_s = float(S[_TSUCC])
    scorer._times = [float(S[_T0]), float(S[_T1]), float(S[_T2])]


_AMP, _HZ, _ENV = (REC_FIELDS.index(f) for f in ("tactor_amp", "tactor_hz", "tactor_env"))


@njit(cache=True, nogil=True)
def tactor_window(rec, k0, k):
    """What the tactor did in ticks ``k0`` … ``k − 1`` (the last policy period), from the
    records ``rec``: ``(max amplitude, last frequency, min envelope, max envelope)``; zeros when
    the window is empty."""
    if k <= k0:
        return 0.0, 0.0, 0.0, 0.0
    amp = rec[_AMP, k0]
    lo = hi = rec[_ENV, k0]
    for i in range(k0 + 1, k):
        a = rec[_AMP, i]
        if a > amp:
            amp = a
        e = rec[_ENV, i]
        if e < lo:
            lo = e
        if e > hi:
            hi = e
    return amp, rec[_HZ, k - 1], lo, hi


@njit(cache=True, nogil=True)
def _speed_clear(S):
    for i in range(8):
        S[_SN + i] = 0.0
    S[_LAST_T] = -math.inf
    S[_NH] = S[_NL] = S[_OH] = S[_OL] = 0.0


@njit(cache=True, nogil=True)
def _speed(t, x, y, z, G, S, RN, RO):
    """``_WindowSpeed.update``: the two deques as rings (head index, length), the same sums."""
    if not t > S[_LAST_T] or t - S[_LAST_T] > G[_WIN]:
        _speed_clear(S)
    S[_LAST_T] = t
    cap = RN.shape[0]
    nh, nl, oh, ol = int(S[_NH]), int(S[_NL]), int(S[_OH]), int(S[_OL])
    if nl == cap:
        raise RuntimeError("the scorer's window outgrew its ring (the tick changed?)")
    j = (nh + nl) % cap
    RN[j, 0], RN[j, 1], RN[j, 2], RN[j, 3] = t, x, y, z
    nl += 1
    S[_SN] += t
    S[_SN + 1] += x
    S[_SN + 2] += y
    S[_SN + 3] += z
    edge = t - G[_HWIN]
    while RN[nh, 0] <= edge:
        if ol == cap:
            raise RuntimeError("the scorer's window outgrew its ring (the tick changed?)")
        jo = (oh + ol) % cap
        for i in range(4):
            r = RN[nh, i]
            RO[jo, i] = r
            S[_SN + i] -= r
            S[_SO + i] += r
        ol += 1
        nh = (nh + 1) % cap
        nl -= 1
    edge -= G[_HWIN]
    while ol > 0 and RO[oh, 0] <= edge:
        for i in range(4):
            S[_SO + i] -= RO[oh, i]
        oh = (oh + 1) % cap
        ol -= 1
    S[_NH], S[_NL], S[_OH], S[_OL] = nh, nl, oh, ol
    if ol == 0:
        return math.inf
    a, b = 1.0 / nl, 1.0 / ol
    dt = S[_SN] * a - S[_SO] * b
    if not dt > 0.0:
        return math.inf
    d1 = S[_SN + 1] * a - S[_SO + 1] * b
    d2 = S[_SN + 2] * a - S[_SO + 2] * b
    d3 = S[_SN + 3] * a - S[_SO + 3] * b
    return math.sqrt(d1 * d1 + d2 * d2 + d3 * d3) / dt


@njit(cache=True, nogil=True)
def _score(t, x, y, z, w, qx, qy, qz, hand_open, G, S, RN, RO):
    """``TrialScorer.update`` with an orientation: the same rules; -1 for a zero quaternion."""
    if S[_SUCC] != 0.0:
        return 0
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z) and math.isfinite(t)):
        S[_SINCE] = math.nan
        _speed_clear(S)
        return 0
    n = w * w + qx * qx + qy * qy + qz * qz
    if not n > 0 or not math.isfinite(n):
        return -1
    az = (1.0 - 2.0 * (qx * qx + qy * qy)) / n
    half = G[_HALF]
    a = abs(az)
    low_z = z - a * half - G[_RAD] * math.sqrt(max(0.0, 1.0 - a * a))
    ax = 2.0 * (qx * qz + w * qy) / n
    ay = 2.0 * (qy * qz - w * qx) / n
    s = -half if az >= 0 else half
    bx, by = x + s * ax, y + s * ay
    held = not hand_open
    if S[_SCORE] < SCORE_LIFTED and held:
        outside = abs(bx - G[_SX]) > G[_SHX] or abs(by - G[_SY]) > G[_SHY]
        if low_z > G[_LIFT_Z] or (outside and low_z > G[_TABLE_LIFT]):
            S[_SCORE] = SCORE_LIFTED
            S[_T0] = t
    ex, ey = G[_EX], G[_EY]
    dx, dy = x - ex, y - ey
    if (S[_SCORE] == SCORE_LIFTED and held and low_z > G[_TABLE_LIFT]
            and math.sqrt(dx * dx + dy * dy) < G[_NEAR_R]):
        S[_SCORE] = SCORE_NEAR
        S[_T1] = t
    speed = _speed(t, x, y, z, G, S, RN, RO) if S[_SCORE] >= SCORE_NEAR else math.inf
    inside = (abs(x - ex) <= G[_EHX] and abs(y - ey) <= G[_EHY]
              and abs(low_z - G[_EFLOOR]) <= G[_FTOL])
    if S[_SCORE] >= SCORE_NEAR and inside and hand_open and speed < G[_REST]:
        if not math.isfinite(S[_SINCE]):
            S[_SINCE] = t
        if t - S[_SINCE] >= G[_SETTLE]:
            S[_SCORE] = SCORE_PLACED
            S[_SUCC] = 1.0
            S[_TSUCC] = t
            S[_T2] = t
    else:
        S[_SINCE] = math.nan
    return 0


@njit(cache=True, nogil=True)
def run_ticks(step, k, n, emg, t, dt, tick_s, near, m_ptr, d_ptr, sd, noise, kn, K, J, F, I, ctrl,
              act, qpos, rec, side, fast, slow, rows, i_opos, i_p, strip, G, S, RN, RO):
    """Ticks ``k`` … ``k + n − 1`` of a trial (sEMG ``emg[i]`` in tick ``k + i``; the bench's
    noise from index ``kn``; ``t`` the physics clock, advanced by ``dt`` per step): read, control,
    motor, ``mj_step``, record, score. Returns ``(k, kn, t, status)`` after the last tick run:
    status 1 at a success (the loop stops in its tick; once placed, later calls run on), −1 for a
    zero object quaternion, else 0.
    The caller keeps ``kn + n`` within the noise block. ``step`` is
    :data:`myotact.bench.fast.MJ_STEP_ADDRESS`, the address of ``mj_step`` (an argument, not a
    global, so that numba can cache this function's machine code)."""
    nsd = sd.shape[0]
    placed = S[_SUCC] != 0.0
    for i in range(n):
        p, c = _bf.volts(kn, t, sd, noise, K, J)
        kn += 1
        ef, ex = emg[i, 0], emg[i, 1]
        cmd = _cf._tick(t, ef, ex, p, c, F, I)
        _bf.motor(cmd[5], ctrl, act, qpos, K, J)
        _bf.call_step(step, m_ptr, d_ptr)
        t += dt
        for j in range(nsd):
            rows[k, j] = sd[j]
        rec[0, k] = ef
        rec[1, k] = ex
        rec[2, k] = cmd[1]
        rec[3, k] = cmd[2]
        rec[4, k] = cmd[3]
        rec[5, k] = cmd[4]
        rec[6, k] = cmd[5]
        rec[7, k] = p
        rec[8, k] = c
        rec[9, k] = cmd[7]
        rec[10, k] = cmd[8]
        rec[11, k] = cmd[9]
        rec[12, k] = cmd[10]
        side[k] = cmd[6]
        fast[k] = cmd[11]
        slow[k] = cmd[12]
        ts = k * tick_s
        k += 1
        tot = 0.0
        for j in strip:
            tot += sd[j]
        hand_open = sd[i_p] + tot < 0.3
        if S[_SCORE] > near or not hand_open:
            st = _score(ts, sd[i_opos], sd[i_opos + 1], sd[i_opos + 2], sd[i_opos + 3],
                        sd[i_opos + 4], sd[i_opos + 5], sd[i_opos + 6], hand_open, G, S, RN, RO)
            if st < 0:
                return k, kn, t, st
            if S[_SUCC] != 0.0 and not placed:
                return k, kn, t, 1
    return k, kn, t, 0


#: ``run_period`` statuses beyond ``run_ticks``' (nothing of the period run)
NEED_NOISE, NEED_ROWS, BAD_TARGET, BAD_INTENT = -10, -11, -12, -13


@njit(cache=True, nogil=True)
def sense(rec, k0, k, sd, K, J, efc_force, efc_id, efc_type, nefc, out):
    """What the participant perceives at tick ``k``, into ``out``: the tactor window of ticks
    ``k0`` … ``k − 1`` (:func:`tactor_window`, ``out[0:4]``) and the bench's proprioception
    (:func:`myotact.bench.fast.proprio`, ``out[4:13]``)."""
    out[0], out[1], out[2], out[3] = tactor_window(rec, k0, k)
    _bf.proprio(sd, K, J, efc_force, efc_id, efc_type, nefc, out, 4)


@njit(cache=True, nogil=True)
def run_period(step, k, n, n_emg, wt, u_f, u_x, ES, EI, EC, ebuf, ez, edec, emg, mocap, mquat,
               efc_force, efc_id, efc_type, nefc, t, dt, tick_s, near, m_ptr, d_ptr, sd, noise,
               kn, K, J, F, I, ctrl, act, qpos, rec, side, fast, slow, rows, i_opos, i_p, strip,
               G, S, RN, RO):
    """One policy period after the decision: the wrist target ``wt`` (position, quaternion:
    :func:`myotact.bench.fast.wrist_target`), the period's sEMG of the intents ``u_f``, ``u_x``
    (``n_emg`` ≥ ``n`` samples: :func:`myotact.participants.emg.block_kernel` into ``emg``),
    then :func:`run_ticks` of ``n`` ticks. Returns what ``run_ticks`` returns, or — with
    nothing done — ``NEED_NOISE`` (the bench's noise block ends within the period: the caller
    runs the reference's steps), ``NEED_ROWS`` (the synthesiser's rows do not cover it: the
    caller refills them and calls again), ``BAD_TARGET`` or ``BAD_INTENT`` (the caller runs
    the reference's steps, which raise its error)."""
    if kn + n > noise.shape[0] // 2:
        return k, kn, t, NEED_NOISE
    if not _em.rows_cover(n_emg, EI, EC, ebuf, ez, edec):
        return k, kn, t, NEED_ROWS
    if not (math.isfinite(u_f) and math.isfinite(u_x)):
        return k, kn, t, BAD_INTENT
    if _bf.wrist_target(wt, sd, mocap, mquat, efc_force, efc_id, efc_type, nefc, K, J) != 0:
        return k, kn, t, BAD_TARGET
    _em.block_kernel(emg, n_emg, u_f, u_x, ES, EI, EC, ebuf, ez, edec)
    return run_ticks(step, k, n, emg, t, dt, tick_s, near, m_ptr, d_ptr, sd, noise, kn, K, J, F,
                     I, ctrl, act, qpos, rec, side, fast, slow, rows, i_opos, i_p, strip, G, S,
                     RN, RO)


#: the kernels of this module whose machine code includes kernels of other modules
_CALLERS = (run_ticks, run_period, sense)
#: the stamp, beside numba's cache, of the other modules' sources those were compiled with
STAMP = "fastloop.callees"


def refresh_cache() -> bool:
    """numba keys a cached kernel on its own file only, but :func:`run_ticks`, :func:`run_period`
    and :func:`sense` compile in kernels of ``bench.fast``, ``control.fast`` and
    ``participants.emg``: when one of those files changed since the cache was written (a
    SHA-256 of their sources, kept in :data:`STAMP` beside the cache), their cache is flushed
    so that they are compiled again. Called at import; True when it flushed."""
    h = hashlib.sha256()
    for mod in (_bf, _cf, _em):
        h.update(Path(mod.__file__).read_bytes())
    digest = h.hexdigest()
    try:
        stamp = Path(run_ticks._cache.cache_path) / STAMP
        if stamp.exists() and stamp.read_text() == digest:
            return False
        for kernel in _CALLERS:
            kernel._cache.flush()
        stamp.write_text(digest)
    except (AttributeError, OSError):     # another numba's cache layout, or not writable
        return False
    return True


refresh_cache()


class SensorTap:
    """Fast per-tick access to the bench's motion capture and true sensor forces (recording and
    scoring only): one copy of MuJoCo's sensordata per tick, decoded after the trial."""

    def __init__(self, bench):
        m = bench.model
        adr = lambda name: int(m.sensor_adr[m.sensor(name).id])   # noqa: E731
        self.sd = bench.data.sensordata
        self.n = int(self.sd.shape[0])
        self.i_opos = adr("object_pos")
        if adr("object_quat") != self.i_opos + 3:
            raise RuntimeError("bench sensors object_pos and object_quat are not adjacent")
        self.i_pressure = adr("thumb_pressure")
        self.i_ftip, self.i_ttip = adr("finger_tip_pos"), adr("thumb_tip_pos")
        self.i_pfz = adr("plate_force") + 2
        touch = [int(m.sensor_adr[i]) for i in range(m.nsensor)
                 if m.sensor_type[i] == mujoco.mjtSensor.mjSENS_TOUCH
                 and int(m.sensor_adr[i]) != self.i_pressure]
        self.strip = np.array(sorted(touch), dtype=np.int64)
        # tare of the force plate: the bench's own tared reading at this instant
        self.tare_z = float(self.sd[self.i_pfz]) - float(bench.truth().plate_force_n)


class CompiledTicks:
    """A trial's ticks between two decisions as :func:`run_ticks` calls, on the bench's and the
    controller's own arrays (:class:`~myotact.control.fast.FastController` on a compiled
    ``Bench``), recording into the given arrays and scoring with ``scorer`` (reset).

        ticks = CompiledTicks(bench, controller, scorer, rec, side, fast, slow, rows, tap, near)
        k, success = ticks.run(k, n, emg_block)     # after each decision
        ticks.finish()                              # the outcome into ``scorer``

    ``rec`` is (len(REC_FIELDS), n_max), ``side``/``fast``/``slow`` int8 (n_max,), ``rows``
    (n_max, tap.n); ``near``: the score above which the scorer runs with the hand open."""

    def __init__(self, bench, controller, scorer, rec, side, fast, slow, rows, tap: SensorTap,
                 near: float):
        if not AVAILABLE:
            raise RuntimeError("MuJoCo's shared library was not found: the compiled trial loop "
                               "is unavailable (run the Python loop)")
        m, d = bench.model, bench.data
        self.bench, self.data, self.scorer = bench, d, scorer
        self.dt = float(m.opt.timestep)
        self.G, self.S, self.RN, self.RO = scorer_arrays(scorer, TICK_S)
        self.args = (TICK_S, near, m._address, d._address, d.sensordata)
        self.state = (bench._K, bench._J, controller._F, controller._I, d.ctrl, d.act, d.qpos,
                      rec, side, fast, slow, rows, tap.i_opos, tap.i_pressure, tap.strip,
                      self.G, self.S, self.RN, self.RO)
        # the fused period (sense, period)
        self.rec, self.sd, self.K, self.J = rec, d.sensordata, bench._K, bench._J
        self._mocap, self._mquat = d.mocap_pos, d.mocap_quat
        self._out = np.zeros(13)
        self._wt = np.zeros(7)
        self._emg = np.zeros((0, 2))
        self._efc = None

    def run(self, k: int, n: int, block) -> tuple[int, bool]:
        """Ticks ``k`` … ``k + n − 1`` with the sEMG ``block`` (n, 2); ``(next k, success)``."""
        block = np.ascontiguousarray(block, dtype=float)
        b, d = self.bench, self.data
        i = 0
        while i < n:
            noise, kn, m = b._noise_span(n - i)
            k1, kn, t1, status = run_ticks(_bf.MJ_STEP_ADDRESS, k, m, block[i:i + m], d.time,
                                           self.dt, *self.args, noise, kn, *self.state)
            i += k1 - k
            k, success = self._after(k1, kn, t1, status)
            if success:
                return k, True
        return k, False

    def sense(self, k0: int, k: int) -> np.ndarray:
        """The percepts at tick ``k`` (:func:`sense`): ``[tactor amp, hz, min env, max env,
        wrist x, y, z, wrist force x, y, z, finger speed, stalled, fell]`` (a reused array).
        The constraint arrays read here serve the next :meth:`period`."""
        d = self.data
        self._efc = efc = (d.efc_force, d.efc_id, d.efc_type, d.nefc)
        sense(self.rec, k0, k, self.sd, self.K, self.J, *efc, self._out)
        return self._out

    def period(self, k: int, n: int, action, synth, n_emg: int) -> tuple[int, bool]:
        """After :meth:`sense` and the decision ``action`` (an ``Action``), the period's
        ``n`` ticks: the wrist target, ``n_emg`` ≥ ``n`` samples of the sEMG of ``synth`` (an
        ``EmgSynth``; a trial's last period may run fewer ticks than its block) and the ticks,
        in one compiled call (:func:`run_period`); ``(next k, success)``. Where that call
        cannot run (a new noise block within the period, a target or intent the reference
        rejects), the reference's steps: ``set_wrist_target``, ``synthesise``, :meth:`run`."""
        efc, self._efc = self._efc, None
        if efc is None:
            raise RuntimeError("CompiledTicks.period without sense() in this period")
        if not n_emg >= n:
            raise ValueError(f"n_emg = {n_emg}: expected at least the period's {n} ticks")
        if self._emg.shape[0] < n_emg:
            self._emg = np.zeros((n_emg, 2))
        wt = self._wt
        d = self.data
        eargs = synth.kernel_arrays()      # current: a refill rebinds the synthesiser's rows
        try:
            wt[0:3] = action.wrist_pos
            wt[3:7] = action.wrist_quat    # None → NaN: the reference's call takes it
            u_f, u_x = float(action.flexor), float(action.extensor)
        except (TypeError, ValueError):    # not 3 + 4 numbers: the reference's calls say so
            st = BAD_TARGET
        else:
            st = NEED_ROWS
        while st == NEED_ROWS:
            k1, kn, t1, st = run_period(_bf.MJ_STEP_ADDRESS, k, n, n_emg, wt, u_f, u_x, *eargs,
                                        self._emg, self._mocap, self._mquat, *efc, d.time,
                                        self.dt, *self.args, self.bench._noise_a, self.bench._k,
                                        *self.state)
            if st == NEED_ROWS:            # refill the synthesiser's rows, then run it
                eargs = synth.kernel_args(n_emg)
        if st <= NEED_NOISE:
            u_f, u_x = action.flexor, action.extensor
            self.bench.set_wrist_target(action.wrist_pos, action.wrist_quat)
            return self.run(k, n, synth.synthesise(u_f, u_x, n_emg))
        return self._after(k1, kn, t1, st)

    def _after(self, k1: int, kn: int, t1: float, status: int) -> tuple[int, bool]:
        b, d = self.bench, self.data
        b._k = kn
        b._motor = float(b._K[MOTOR_K])
        if d.time != t1:
            raise RuntimeError(f"the compiled trial loop's clock {t1!r} s differs from "
                               f"MuJoCo's {d.time!r} s (an integrator that does not add "
                               "opt.timestep per step?)")
        if status < 0:
            raise ValueError("object_quat: expected a non-zero unit quaternion (w, x, y, z)"
                             f" at t = {d.time:.3f} s")
        return k1, status == 1

    def finish(self) -> None:
        """The scorer's state back into the :class:`TrialScorer`."""
        scorer_result(self.scorer, self.S)
