"""The bench's per-tick Python compiled with numba: the same arithmetic as :class:`Bench`'s
reference methods, over the bench's own MuJoCo arrays.

    bench = Bench(config, seed=1)                  # compiled=True (default): these kernels
    bench = Bench(config, seed=1, compiled=False)  # the readable Python reference

Three kernels, each called once per tick from the unchanged public methods:

* :func:`volts` — ``Bench.sensor_volts``: the thumb pad's force through the fabric stack (lags,
  hysteresis, creep; :class:`~myotact.bench.sensors.FabricStack`), the divider, the strip's
  force-weighted coordinate, the noise (read from the block the bench's numpy Generator drew)
  and the ADC;
* :func:`motor` — ``Bench.set_motor``: clamping and the set-point's stall rules on
  ``data.ctrl``/``data.act``;
* :func:`wrist_free` / :func:`wrist_limited` — ``Bench._limit_wrist_lead``: the arm's force
  limit on ``data.mocap_pos``, reading the weld's rows of ``data.efc_*`` only when the target
  leads the hand (the free-motion test needs no constraint arrays).

The same operations in the same order, without fast-math (so the same IEEE results, checked
tick by tick in ``tests/bench/test_fast.py``). State and constants live in two arrays the bench
lays out at construction (``K``: float64, ``J``: int64; offsets below); the MuJoCo arrays are
passed as the bench's numpy views (no copies). Importing this module loads numba's cached
machine code (the first import on a machine compiles, a few seconds).
"""
from __future__ import annotations

import ctypes
import glob
import math
import os

import mujoco
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["volts", "motor", "wrist_free", "wrist_limited", "proprio", "wrist_target", "K_SIZE", "J_SIZE", "MJ_STEP",
           "MJ_STEP_ADDRESS", "call_step"]

# float64 constants and state (K)
(SUP, RREF, ROPEN, R1N, ALPHA, F_OPEN, PN, CN, FMIN, VLO, VSPAN, ALO, AHI, ASTEP,
 TAU_RISE, TAU_FALL, PLAY, CREEP, CREEP_T0,
 FAB_X, FAB_Y, FAB_OUT, FAB_SINCE, FAB_T,
 OMEGA_MAX, TRAVEL, MOTOR, ACT_PREV,
 WF_MAX, WD_LIM, FINGER_LEN, VMAX, FLOOR_SOUND_Z) = range(33)
STRIP_COORD = 34            # K[STRIP_COORD:STRIP_COORD + n_strip]: the strip sites' coordinate s
# int64 indices and flags (J)
(I_PRESSURE, STRIP0, NSTRIP, I_FCONTACT, PFAIL, CFAIL, QADR_FINGER, PROP_GRIP, I_WPOS,
 WELD_ID, WELD_ROW, EQ_TYPE, I_FSPEED, I_OBJ_Z) = range(14)
J_SIZE = 14


def K_SIZE(n_strip: int) -> int:
    return STRIP_COORD + n_strip


_F8, _I8 = types.float64, types.int64
_A8 = types.float64[::1]
_AI = types.int64[::1]
_A32 = types.int32[::1]
_M8 = types.float64[:, ::1]


@njit(cache=True, nogil=True)
def _adc(v, K):
    lo = K[ALO]
    hi = K[AHI]
    if v <= lo:
        return lo
    if v >= hi:
        return hi
    st = K[ASTEP]
    if st != 0.0:
        return lo + round((v - lo) / st) * st
    return v


@njit(types.UniTuple(_F8, 2)(_I8, _F8, _A8, _A8, _A8, _AI), cache=True, nogil=True)
def volts(k, t, sd, noise, K, J):
    """``(pressure_v, contact_v)`` of this tick; ``noise[2k]``, ``noise[2k + 1]`` its samples."""
    # the fabric stack (FabricStack.step)
    f = sd[J[I_PRESSURE]]
    dt = t - K[FAB_T]
    if dt == 0.0:
        out = K[FAB_OUT]
    elif dt < 0.0:                       # a restored snapshot: settled at f
        K[FAB_X] = K[FAB_Y] = K[FAB_OUT] = f
        K[FAB_SINCE] = t if f > K[F_OPEN] else -1.0
        K[FAB_T] = t
        out = f
    else:
        x = K[FAB_X]
        tau = K[TAU_RISE] if f >= x else K[TAU_FALL]
        x = f if tau <= 0.0 else x + (f - x) * -math.expm1(-dt / tau)
        y = K[FAB_Y]
        if y < x:
            y = x
        elif y > x * K[PLAY]:
            y = x * K[PLAY]
        out = y
        if x > K[F_OPEN]:
            if K[FAB_SINCE] < 0.0:
                K[FAB_SINCE] = t
            if K[CREEP] > 0.0:
                out = y * (1.0 + K[CREEP] * math.log10(1.0 + (t - K[FAB_SINCE]) / K[CREEP_T0]))
        else:
            K[FAB_SINCE] = -1.0
        K[FAB_X] = x
        K[FAB_Y] = y
        K[FAB_OUT] = out
        K[FAB_T] = t
    # the divider
    if J[PFAIL]:
        p = 0.0
    else:
        r_s = K[ROPEN]
        if out > K[F_OPEN]:
            r_s = K[R1N] * out ** -K[ALPHA]
        p = _adc(K[SUP] * K[RREF] / (K[RREF] + r_s) + K[PN] * noise[2 * k], K)
    # the contact-location strip: force-weighted mean coordinate
    c = 0.0
    if not J[CFAIL] and sd[J[I_FCONTACT]] > 0.0:
        ftot = 0.0
        fmom = 0.0
        i0 = J[STRIP0]
        for i in range(J[NSTRIP]):
            fi = sd[i0 + i]
            ftot += fi
            fmom += fi * K[STRIP_COORD + i]
        if ftot >= K[FMIN]:
            c = _adc(K[VLO] + fmom / ftot * K[VSPAN] + K[CN] * noise[2 * k + 1], K)
    return p, c


@njit(_F8(_F8, _A8, _A8, _A8, _A8, _AI), cache=True, nogil=True)
def motor(u, ctrl, act, qpos, K, J):
    """Bench.set_motor: the clamped command (returned), ``ctrl[0]`` and the set-point rules."""
    if not u == u:
        u = 0.0
    elif u > 1.0:
        u = 1.0
    elif u < -1.0:
        u = -1.0
    K[MOTOR] = u
    ctrl[0] = u * K[OMEGA_MAX]
    if u > 0.0:
        q = qpos[J[QADR_FINGER]]
        if J[PROP_GRIP]:
            cap = q + K[TRAVEL] * u
            a = act[0]
            if a > cap:
                # max(cap, min(a, act_prev)) with Python's tie and NaN rules
                lo = K[ACT_PREV] if K[ACT_PREV] < a else a
                act[0] = lo if lo > cap else cap
        elif act[0] > q + K[TRAVEL]:
            act[0] = q + K[TRAVEL]
    elif u < 0.0:
        q = qpos[J[QADR_FINGER]]
        if act[0] < q - K[TRAVEL]:
            act[0] = q - K[TRAVEL]
    K[ACT_PREV] = act[0]
    return u


@njit(types.boolean(_F8, _F8, _F8, _A8, _M8, _A8, _AI), cache=True, nogil=True)
def wrist_free(p0, p1, p2, sd, mocap, K, J):
    """Free motion (lead < 2 mm, no limit active): the target written to ``mocap[0]``, True;
    False when the force limit must be evaluated (:func:`wrist_limited`)."""
    i = J[I_WPOS]
    d0 = p0 - sd[i]
    d1 = p1 - sd[i + 1]
    d2 = p2 - sd[i + 2]
    if d0 * d0 + d1 * d1 + d2 * d2 < 4e-6 and K[WD_LIM] == math.inf:
        mocap[0, 0] = p0
        mocap[0, 1] = p1
        mocap[0, 2] = p2
        return True
    return False


@njit(cache=True, nogil=True)
def _weld_rows(efc_id, efc_type, nefc, J):
    """``(count, first, second, third)`` of the weld's equality rows among the ``nefc``."""
    weld = J[WELD_ID]
    eq = J[EQ_TYPE]
    n = 0
    r0 = r1 = r2 = 0
    for r in range(nefc):
        if efc_type[r] == eq and efc_id[r] == weld:
            if n == 0:
                r0 = r
            elif n == 1:
                r1 = r
            elif n == 2:
                r2 = r
            n += 1
    return n, r0, r1, r2


@njit(types.void(_F8, _F8, _F8, _A8, _M8, _A8, _A32, _A32, _I8, _A8, _AI), cache=True,
      nogil=True)
def wrist_limited(p0, p1, p2, sd, mocap, efc_force, efc_id, efc_type, nefc, K, J):
    """Bench._limit_wrist_lead and the write of the (limited) target into ``mocap[0]``."""
    i = J[I_WPOS]
    h0 = sd[i]
    h1 = sd[i + 1]
    h2 = sd[i + 2]
    d0, d1, d2 = p0 - h0, p1 - h1, p2 - h2
    dd = d0 * d0 + d1 * d1 + d2 * d2
    lim = K[WD_LIM]
    weld = J[WELD_ID]
    eq = J[EQ_TYPE]
    # the weld's three translational rows (Bench.wrist_force's search, its cached row)
    j = J[WELD_ROW]
    f0 = f1 = f2 = 0.0
    if j + 3 <= nefc and efc_id[j] == weld and efc_type[j] == eq:
        f0, f1, f2 = efc_force[j], efc_force[j + 1], efc_force[j + 2]
    else:
        n, r0, r1, r2 = _weld_rows(efc_id, efc_type, nefc, J)
        if n >= 3:
            J[WELD_ROW] = r0
            f0, f1, f2 = efc_force[r0], efc_force[r1], efc_force[r2]
    ff = f0 * f0 + f1 * f1 + f2 * f2
    fmax = K[WF_MAX]
    limited = True
    if ff > fmax * fmax:
        e0 = mocap[0, 0] - h0
        e1 = mocap[0, 1] - h1
        e2 = mocap[0, 2] - h2
        lead = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        v = lead * fmax / math.sqrt(ff)
        lim = v if v > 1e-4 else 1e-4            # max(1e-4, v) with Python's tie rule
    elif lim != math.inf:
        lim *= 1.05
        if lim > 0.05:
            lim = math.inf
    else:
        limited = False
    if limited:
        K[WD_LIM] = lim
        dist = math.sqrt(dd)
        if dist > lim:
            k = lim / dist
            p0, p1, p2 = h0 + d0 * k, h1 + d1 * k, h2 + d2 * k
    mocap[0, 0] = p0
    mocap[0, 1] = p1
    mocap[0, 2] = p2


@njit(cache=True, nogil=True)
def _weld_force(efc_force, efc_id, efc_type, nefc, J):
    """``Bench.wrist_force``: the weld's three translational rows (its cached first row, else
    a search that caches the row found); zeros when they are not found."""
    weld = J[WELD_ID]
    eq = J[EQ_TYPE]
    j = J[WELD_ROW]
    if j + 3 <= nefc and efc_type[j] == eq and efc_id[j] == weld and efc_id[j + 2] == weld:
        return efc_force[j], efc_force[j + 1], efc_force[j + 2]
    n, r0, r1, r2 = _weld_rows(efc_id, efc_type, nefc, J)
    if n < 3:
        return 0.0, 0.0, 0.0
    J[WELD_ROW] = r0
    return efc_force[r0], efc_force[r1], efc_force[r2]


@njit(types.void(_A8, _A8, _AI, _A8, _A32, _A32, _I8, _A8, _I8), cache=True, nogil=True)
def proprio(sd, K, J, efc_force, efc_id, efc_type, nefc, out, o):
    """``Bench.proprioception``'s values into ``out[o:o + 9]``: the wrist's position (3), the
    force of the hand on the arm (3, :func:`_weld_force`), the fingers' speed (m/s), stalled
    (1.0 / 0.0) and the object below the floor-sound height (1.0 / 0.0)."""
    i = J[I_WPOS]
    out[o] = sd[i]
    out[o + 1] = sd[i + 1]
    out[o + 2] = sd[i + 2]
    f0, f1, f2 = _weld_force(efc_force, efc_id, efc_type, nefc, J)
    out[o + 3] = f0
    out[o + 4] = f1
    out[o + 5] = f2
    speed = sd[J[I_FSPEED]] * K[FINGER_LEN]
    motor = abs(K[MOTOR])
    out[o + 6] = speed
    out[o + 7] = 1.0 if motor > 0.05 and abs(speed) < 0.1 * motor * K[VMAX] else 0.0
    out[o + 8] = 1.0 if sd[J[I_OBJ_Z]] < K[FLOOR_SOUND_Z] else 0.0


@njit(types.int64(_A8, _A8, _M8, _M8, _A8, _A32, _A32, _I8, _A8, _AI), cache=True, nogil=True)
def wrist_target(w, sd, mocap, mquat, efc_force, efc_id, efc_type, nefc, K, J):
    """``Bench.set_wrist_target`` with the position ``w[0:3]`` and the quaternion ``w[3:7]``:
    the arm's force limit (:func:`wrist_free`, :func:`wrist_limited`) into ``mocap[0]``, the
    normalised quaternion into ``mquat[0]``. Returns 0; with nothing written, 1 for a position
    not within 10 m, 2 for a quaternion that is not finite and non-zero (the caller then runs
    the reference, which raises)."""
    p0, p1, p2 = w[0], w[1], w[2]
    if not (-10.0 < p0 < 10.0 and -10.0 < p1 < 10.0 and -10.0 < p2 < 10.0):
        return 1
    qw, qx, qy, qz = w[3], w[4], w[5], w[6]
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if not (n > 1e-9 and math.isfinite(n)):
        return 2
    if K[WF_MAX] > 0.0:
        if not wrist_free(p0, p1, p2, sd, mocap, K, J):
            wrist_limited(p0, p1, p2, sd, mocap, efc_force, efc_id, efc_type, nefc, K, J)
    else:
        mocap[0, 0] = p0
        mocap[0, 1] = p1
        mocap[0, 2] = p2
    mquat[0, 0] = qw / n
    mquat[0, 1] = qx / n
    mquat[0, 2] = qy / n
    mquat[0, 3] = qz / n
    return 0


def _load_mj_step():
    """MuJoCo's own ``mj_step(const mjModel*, mjData*)`` from the shared library of the installed
    ``mujoco`` wheel, as a ctypes function that compiled code can call (with the addresses
    ``model._address``, ``data._address``); ``None`` when the library is not found (the callers
    then step through ``mujoco.mj_step``)."""
    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(glob.glob(os.path.join(here, pattern))):
            try:
                fn = ctypes.CDLL(path).mj_step
            except (OSError, AttributeError):
                continue
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            fn.restype = None
            return fn
    return None


#: ``mj_step`` as a ctypes function (the very function ``mujoco.mj_step`` wraps), or None
MJ_STEP = _load_mj_step()
#: its address, for :func:`call_step` (an integer argument is cheaper to pass to a kernel than a
#: ctypes function, which numba converts on every call), or None
MJ_STEP_ADDRESS = (ctypes.cast(MJ_STEP, ctypes.c_void_p).value if MJ_STEP is not None
                   else None)


@intrinsic
def call_step(typingctx, fn, model, data):
    """In a kernel: ``mj_step(model, data)`` through the addresses ``fn`` (:data:`MJ_STEP_ADDRESS`),
    ``model._address`` and ``data._address`` (a machine-level call of ``void fn(void*, void*)``;
    nothing of it is a Python object, so the kernel's machine code can be cached)."""
    sig = types.void(types.uintp, types.uintp, types.uintp)

    def codegen(context, builder, signature, args):
        vp = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [vp, vp])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], vp), builder.inttoptr(args[2], vp)])
        return context.get_dummy_value()

    return sig, codegen
