"""Synthetic surface EMG of the wrist flexor and extensor, from the intended muscle activity.

Model (per channel, sample rate 1 kHz, causal, chunkable, seeded):

1. **Activation dynamics** — first-order, onset faster than offset (``tau_on_s`` < ``tau_off_s``);
   the intent is held constant within a block (the policy's decision period), so the exact
   exponential solution is used per sample.
2. **Shwedyk-type spectrum** — unit white noise shaped by
   ``H(s) = s·ω_h² / ((s + ω_l)(s + ω_h)²)`` (Shwedyk, Balasubramanian & Scott 1977), whose
   power peaks near 80–120 Hz, then band-limited by a 4th-order Butterworth 20–450 Hz (the
   electrode/amplifier band); both filters discretised once, state carried between blocks.
3. **Amplitude** ∝ sqrt(activation) (variance ∝ force, the Shwedyk model), scaled to the
   participant's MVC RMS amplitude (amplifier output, V).
4. **Crosstalk** — each electrode also reads the antagonist's source, a fraction of that source's
   amplitude (``crosstalk``).
5. **Baseline noise** — white, band-limited, ``baseline_rms_v``.
6. **Drift** — a per-channel gain random walk (log gain, σ per √h) and an additive noise floor
   whose amplitude random-walks (the envelope's offset drift, in fraction of MVC per √(10 min)),
   clipped at zero. Re-zeroing the controller removes the offset part, not the gain part.

The block call ``synthesise(intent_flexor, intent_extensor, n)`` returns an (n, 2) float array of
amplifier output volts. Calling it in chunks gives exactly what it gives in one call with the
same intents per chunk (all state — filters, activations, drift — is carried). The per-sample
arithmetic of a block (activation, amplitude, crosstalk, gain, floor, the drift's steps) is
one compiled call (:func:`block_kernel`, numba) on state kept in three small arrays, so that
compiled code elsewhere (the study's trial loop) can run it too (:meth:`EmgSynth.kernel_args`);
the noise is shaped by scipy 2000 samples at a time, the drift's deviates drawn in bulk from
its own generator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import signal

__all__ = ["EmgParams", "EmgSynth", "block_kernel", "rows_cover", "shwedyk_filter"]

_FS = 1000.0


@dataclass(frozen=True)
class EmgParams:
    """Per-participant sEMG parameters (see docs/participants.md for sources)."""

    mvc_rms_flexor_v: float = 0.5       # amplifier output RMS at MVC, V (0.5 mV × 1000)
    mvc_rms_extensor_v: float = 0.5
    crosstalk_fx: float = 0.2           # flexor electrode reads this × extensor source
    crosstalk_xf: float = 0.2           # extensor electrode reads this × flexor source
    baseline_rms_v: float = 0.003       # 3 µV × 1000
    tau_on_s: float = 0.02
    tau_off_s: float = 0.06
    f_low_hz: float = 60.0              # Shwedyk ω_l / 2π
    f_high_hz: float = 120.0            # Shwedyk ω_h / 2π
    gain_walk_per_sqrt_h: float = 0.12  # σ of log gain per √h
    offset_walk_per_sqrt_10min: float = 0.02   # σ of the drift floor, fraction of MVC RMS
    offset_bias_per_10min: float = 0.01        # mean growth of the drift floor (impedance/sweat)


def shwedyk_filter(f_low_hz: float, f_high_hz: float, fs: float = _FS):
    """(b, a) of the discretised Shwedyk shaping filter, normalised to unit output variance
    for unit-variance white input."""
    wl, wh = 2 * np.pi * f_low_hz, 2 * np.pi * f_high_hz
    # analogue zpk: zero at 0, poles at -wl, -wh (double); gain wh^2
    z, p, k = signal.bilinear_zpk([0.0], [-wl, -wh, -wh], wh * wh, fs)
    b, a = signal.zpk2tf(z, p, k)
    # normalise to unit variance of the output (impulse-response energy)
    imp = signal.lfilter(b, a, np.r_[1.0, np.zeros(4095)])
    b = b / np.sqrt(np.sum(imp * imp))
    return b, a


class EmgSynth:
    """Stateful 2-channel sEMG synthesiser for one participant."""

    def __init__(self, params: EmgParams, rng: np.random.Generator, fs: float = _FS):
        if fs <= 900:
            raise ValueError(f"fs = {fs} Hz: the 20–450 Hz sEMG band needs fs > 900 Hz")
        self.p = params
        self.fs = fs
        self.dt = 1.0 / fs
        # independent streams: chunking a block never changes which number goes where
        seeds = rng.integers(0, 2**63 - 1, 3)
        self._rng_src = np.random.default_rng(seeds[0])
        self._rng_base = np.random.default_rng(seeds[1])
        self._rng_drift = np.random.default_rng(seeds[2])
        self._bs, self._as = shwedyk_filter(params.f_low_hz, params.f_high_hz, fs)
        self._sos_bp = signal.butter(4, [20.0, 450.0], btype="bandpass", fs=fs, output="sos")
        # shaping + band-pass of the two muscle sources and of the two noise floors
        self._zs = np.zeros((max(len(self._as), len(self._bs)) - 1, 4))
        self._zbp = np.zeros((self._sos_bp.shape[0], 2, 4))
        # unit-variance correction of the band-pass on the shaped source
        w, h = signal.sosfreqz(self._sos_bp, worN=4096, fs=fs)
        _, hs = signal.freqz(self._bs, self._as, worN=w, fs=fs)
        self._bp_gain = 1.0 / np.sqrt(np.sum(np.abs(h * hs) ** 2) / np.sum(np.abs(hs) ** 2))
        self._buf = np.zeros((0, 6))
        self._mvc = np.array([params.mvc_rms_flexor_v, params.mvc_rms_extensor_v])
        self._mix = np.array([[1.0, params.crosstalk_fx], [params.crosstalk_xf, 1.0]])
        self._zdrift = np.zeros((0, 4))
        self._dec = np.zeros((2, 0))
        # the block kernel's state (S: activations, log gains, floors, clock; I: counters) and
        # constants (C), in arrays that compiled callers pass on (:func:`block_kernel`)
        self._S = np.zeros(_S_SIZE)
        self._I = np.zeros(_I_SIZE, dtype=np.int64)
        self._C = np.zeros(_C_SIZE)
        self._C[_MVC:_MVC + 2] = self._mvc
        self._C[_MIX:_MIX + 4] = self._mix.ravel()
        self._C[_CG:_CG + 3] = self._drift_constants()
        self._C[_STEP] = self.DRIFT_STEP
        self._C[_DT] = self.dt

    # -- state ----------------------------------------------------------------------------
    @property
    def activation(self) -> np.ndarray:
        """Current muscle activations (flexor, extensor), 0..1."""
        return self._S[_ACT:_ACT + 2].copy()

    @property
    def _act(self) -> np.ndarray:
        return self._S[_ACT:_ACT + 2]

    @_act.setter
    def _act(self, value) -> None:
        self._S[_ACT:_ACT + 2] = value

    @property
    def log_gain(self) -> np.ndarray:
        """The channels' log gains (a view: the drift's random walk)."""
        return self._S[_LG:_LG + 2]

    @log_gain.setter
    def log_gain(self, value) -> None:
        self._S[_LG:_LG + 2] = value

    @property
    def drift_floor(self) -> np.ndarray:
        """The channels' drift floors, fraction of MVC RMS (a view)."""
        return self._S[_FL:_FL + 2]

    @drift_floor.setter
    def drift_floor(self, value) -> None:
        self._S[_FL:_FL + 2] = value

    @property
    def t_s(self) -> float:
        """Time synthesised so far, s."""
        return float(self._S[_T])

    @property
    def _n_done(self) -> int:
        return int(self._I[_N_DONE])

    @_n_done.setter
    def _n_done(self, value: int) -> None:
        self._I[_N_DONE] = value

    @property
    def _bi(self) -> int:
        return int(self._I[_BI])

    @_bi.setter
    def _bi(self, value: int) -> None:
        self._I[_BI] = value

    @property
    def _zi(self) -> int:
        return int(self._I[_ZI])

    @_zi.setter
    def _zi(self, value: int) -> None:
        self._I[_ZI] = value

    #: drift is updated on a fixed grid of this many samples (100 ms at 1 kHz)
    DRIFT_STEP = 100

    def _drift_constants(self) -> tuple[float, float, float]:
        """Per drift step: σ of the log gain's step, the floor's mean step and its σ."""
        dt_s = self.DRIFT_STEP * self.dt
        p = self.p
        return (p.gain_walk_per_sqrt_h * float(np.sqrt(dt_s / 3600.0)),
                p.offset_bias_per_10min * dt_s / 600.0,
                p.offset_walk_per_sqrt_10min * float(np.sqrt(dt_s / 600.0)))

    #: drift steps' normal deviates are drawn this many steps at a time (the same stream)
    DRIFT_DRAW = 64

    def _drift_rows(self, n: int) -> int:
        """Index in ``_zdrift`` of the drift steps a block of ``n`` samples will take (four
        standard normal deviates each, from the drift's own generator, in order)."""
        need = (self._n_done % self.DRIFT_STEP + n) // self.DRIFT_STEP
        if self._zi + need > self._zdrift.shape[0]:
            more = self._rng_drift.standard_normal((max(need, self.DRIFT_DRAW), 4))
            self._zdrift = np.vstack((self._zdrift[self._zi:], more))
            self._zi = 0
        return self._zi

    #: unit noise is generated (and shaped) this many samples at a time; it does not depend on
    #: the intent, so pre-generating it keeps the output identical for any chunking
    NOISE_CHUNK = 2000

    def _refill(self) -> None:
        m = self.NOISE_CHUNK
        white = self._rng_src.standard_normal((m, 4))
        shaped, self._zs = signal.lfilter(self._bs, self._as, white, axis=0, zi=self._zs)
        shaped, self._zbp = signal.sosfilt(self._sos_bp, shaped, axis=0, zi=self._zbp)
        shaped *= self._bp_gain
        base = self._rng_base.standard_normal((m, 2)) * self.p.baseline_rms_v
        self._buf = np.hstack((shaped, base))
        self._bi = 0

    def _noise_rows(self, n: int) -> int:
        """Index in ``_buf`` of the next ``n`` noise rows (shaped 0–3, baseline 4–5), refilled
        (the unused rest first) when fewer are left: the same rows, in the same order, for any
        chunking."""
        if self._bi + n > self._buf.shape[0]:
            rest = self._buf[self._bi:]
            while rest.shape[0] < n:
                self._refill()
                rest = np.vstack((rest, self._buf))
            self._buf, self._bi = rest, 0
        return self._bi

    def _decay(self, n: int) -> np.ndarray:
        """exp(−k·dt/τ) for k = 1 … (at least) n: row 0 the onset, row 1 the offset time
        constant (element k − 1 depends only on k: a longer table has the same first n)."""
        if self._dec.shape[1] < n:
            k = np.arange(1, max(n, 16) + 1) * self.dt
            self._dec = np.vstack((np.exp(-k / self.p.tau_on_s), np.exp(-k / self.p.tau_off_s)))
        return self._dec

    def kernel_args(self, n: int) -> tuple:
        """For a compiled caller of :func:`block_kernel` that synthesises the next ``n``
        samples: ``(S, I, C, noise rows, drift deviates, decay table)``, the rows refilled as
        :meth:`synthesise` would before its block."""
        self._decay(n)
        self._noise_rows(n)
        self._drift_rows(n)
        return self.kernel_arrays()

    def kernel_arrays(self) -> tuple:
        """``(S, I, C, noise rows, drift deviates, decay table)`` as they are (no refill)."""
        return self._S, self._I, self._C, self._buf, self._zdrift, self._dec

    def synthesise(self, intent_flexor: float, intent_extensor: float, n: int) -> np.ndarray:
        """The next ``n`` samples (V) of (flexor, extensor) electrode output."""
        u_f, u_x = float(intent_flexor), float(intent_extensor)
        if not (math.isfinite(u_f) and math.isfinite(u_x)):
            raise ValueError(f"intent ({u_f}, {u_x}) is not finite")
        u_f = 0.0 if u_f < 0.0 else 1.0 if u_f > 1.0 else u_f
        u_x = 0.0 if u_x < 0.0 else 1.0 if u_x > 1.0 else u_x
        n = int(n)
        out = np.empty((n, 2))
        if n <= 0:
            return out
        block_kernel(out, n, u_f, u_x, *self.kernel_args(n))
        return out

    def hold(self, intent_flexor: float, intent_extensor: float, duration_s: float,
             block: int = 10) -> np.ndarray:
        """Samples of holding an intent for ``duration_s`` (e.g. a calibration window)."""
        n = int(round(duration_s * self.fs))
        out = [self.synthesise(intent_flexor, intent_extensor, min(block, n - i))
               for i in range(0, n, block)]
        return np.concatenate(out) if out else np.zeros((0, 2))


# the kernel's state S (float64), counters I (int64) and constants C (float64): offsets
_ACT, _LG, _FL, _T, _S_SIZE = 0, 2, 4, 6, 7
_N_DONE, _BI, _ZI, _I_SIZE = 0, 1, 2, 3
_MVC, _MIX, _CG, _CB, _CW, _STEP, _DT, _C_SIZE = 0, 2, 6, 7, 8, 9, 10, 11


@njit(cache=True, nogil=True)
def rows_cover(n, I, C, buf, z, dec):
    """True when the rows ``buf[I[BI]:]``, ``z[I[ZI]:]`` and the decay table ``dec`` cover a
    block of ``n`` samples (:func:`block_kernel` may run)."""
    step = int(C[_STEP])
    return (I[_BI] + n <= buf.shape[0] and n <= dec.shape[1]
            and I[_ZI] + (I[_N_DONE] % step + n) // step <= z.shape[0])


@njit(cache=True, nogil=True)
def block_kernel(out, n, u_f, u_x, S, I, C, buf, z, dec):
    """One block of ``n`` samples of intents ``u_f``, ``u_x`` (clamped to 0…1 here) into
    ``out``; the state ``S``, ``I`` updated in place. Returns −1 (nothing done) for an intent
    that is not finite, else 0. The rows ``buf[I[BI]:]``, ``z[I[ZI]:]`` and the decay table
    ``dec`` must cover the block (:meth:`EmgSynth.kernel_args`).

    Per sample and channel: activation ``u + (a0 − u)·exp(−k·dt/τ)`` (``dec``: onset when
    ``u ≥ a0``, else offset), source ``noise·sqrt(activation)·MVC``, crosstalk ``mix ·
    sources``, then ``electrode·exp(log gain) + noise'·floor·MVC + baseline``. Every ``step``
    samples (counted from the synthesiser's start) the drift takes a step with the deviates
    ``z[zi]``: log gains ``+= c_g·z``, floors ``+= c_b + c_w·z``, clipped to 0…1."""
    if not (math.isfinite(u_f) and math.isfinite(u_x)):
        return -1
    u_f = 0.0 if u_f < 0.0 else 1.0 if u_f > 1.0 else u_f
    u_x = 0.0 if u_x < 0.0 else 1.0 if u_x > 1.0 else u_x
    a_f, a_x = S[_ACT], S[_ACT + 1]
    r_f = 0 if u_f >= a_f else 1                   # onset faster than offset
    r_x = 0 if u_x >= a_x else 1
    bi, zi, n_done = I[_BI], I[_ZI], I[_N_DONE]
    step = int(C[_STEP])
    c_g, c_b, c_w = C[_CG], C[_CB], C[_CW]
    mvc_f, mvc_x = C[_MVC], C[_MVC + 1]
    m00, m01, m10, m11 = C[_MIX], C[_MIX + 1], C[_MIX + 2], C[_MIX + 3]
    i = 0
    while i < n:
        g_f, g_x = math.exp(S[_LG]), math.exp(S[_LG + 1])
        fl_f, fl_x = S[_FL] * mvc_f, S[_FL + 1] * mvc_x
        while i < n:
            r = bi + i
            s_f = buf[r, 0] * math.sqrt(u_f + (a_f - u_f) * dec[r_f, i]) * mvc_f
            s_x = buf[r, 1] * math.sqrt(u_x + (a_x - u_x) * dec[r_x, i]) * mvc_x
            e_f = s_f * m00 + s_x * m01
            e_x = s_f * m10 + s_x * m11
            out[i, 0] = e_f * g_f + buf[r, 2] * fl_f + buf[r, 4]
            out[i, 1] = e_x * g_x + buf[r, 3] * fl_x + buf[r, 5]
            i += 1
            n_done += 1
            if n_done % step == 0:
                S[_LG] += c_g * z[zi, 0]
                S[_LG + 1] += c_g * z[zi, 1]
                for c in range(2):
                    f = S[_FL + c] + (c_b + c_w * z[zi, 2 + c])
                    S[_FL + c] = 0.0 if f < 0.0 else 1.0 if f > 1.0 else f
                zi += 1
                break
    S[_ACT] = u_f + (a_f - u_f) * dec[r_f, n - 1]
    S[_ACT + 1] = u_x + (a_x - u_x) * dec[r_x, n - 1]
    S[_T] += n * C[_DT]
    I[_BI] = bi + n
    I[_ZI] = zi
    I[_N_DONE] = n_done
    return 0
