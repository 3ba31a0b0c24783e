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
one compiled call (:func:`_block`, numba); the noise is shaped by scipy 2000 samples at a time,
the drift's deviates drawn in bulk from its own generator.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy import signal

__all__ = ["EmgParams", "EmgSynth", "shwedyk_filter"]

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
        self._n_done = 0
        self._bs, self._as = shwedyk_filter(params.f_low_hz, params.f_high_hz, fs)
        self._sos_bp = signal.butter(4, [20.0, 450.0], btype="bandpass", fs=fs, output="sos")
        # shaping + band-pass of the two muscle sources and of the two noise floors
        self._zs = np.zeros((max(len(self._as), len(self._bs)) - 1, 4))
        self._zbp = np.zeros((self._sos_bp.shape[0], 2, 4))
        # unit-variance correction of the band-pass on the shaped source
        w, h = signal.sosfreqz(self._sos_bp, worN=4096, fs=fs)
        _, hs = signal.freqz(self._bs, self._as, worN=w, fs=fs)
        self._bp_gain = 1.0 / np.sqrt(np.sum(np.abs(h * hs) ** 2) / np.sum(np.abs(hs) ** 2))
        self._act = np.zeros(2)
        self._buf = np.zeros((0, 6))
        self._bi = 0
        self._mvc = np.array([params.mvc_rms_flexor_v, params.mvc_rms_extensor_v])
        self._mix = np.array([[1.0, params.crosstalk_fx], [params.crosstalk_xf, 1.0]])
        self._decays: dict = {}
        self.log_gain = np.zeros(2)
        self.drift_floor = np.zeros(2)      # fraction of MVC RMS
        self._zdrift = np.zeros((0, 4))
        self._zi = 0
        self._cdrift = self._drift_constants()
        self.t_s = 0.0

    # -- state ----------------------------------------------------------------------------
    @property
    def activation(self) -> np.ndarray:
        """Current muscle activations (flexor, extensor), 0..1."""
        return self._act.copy()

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

    def _decay(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """exp(−k·dt/τ) for k = 1 … n, for the onset and the offset time constant."""
        tab = self._decays.get(n)
        if tab is None:
            k = np.arange(1, n + 1) * self.dt
            tab = self._decays[n] = (np.exp(-k / self.p.tau_on_s), np.exp(-k / self.p.tau_off_s))
        return tab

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
        on, off = self._decay(n)
        act = self._act
        dec_f = on if u_f >= act[0] else off          # onset faster than offset
        dec_x = on if u_x >= act[1] else off
        bi = self._noise_rows(n)
        zi = self._drift_rows(n)
        c_g, c_b, c_w = self._cdrift
        self._n_done, self._zi = _block(out, n, u_f, u_x, act, dec_f, dec_x, self._buf, bi,
                                        self._mvc, self._mix, self.log_gain, self.drift_floor,
                                        self._zdrift, zi, self._n_done, self.DRIFT_STEP, c_g,
                                        c_b, c_w)
        self._bi = bi + n
        self.t_s += n * self.dt
        return out

    def hold(self, intent_flexor: float, intent_extensor: float, duration_s: float,
             block: int = 10) -> np.ndarray:
        """Samples of holding an intent for ``duration_s`` (e.g. a calibration window)."""
        n = int(round(duration_s * self.fs))
        out = [self.synthesise(intent_flexor, intent_extensor, min(block, n - i))
               for i in range(0, n, block)]
        return np.concatenate(out) if out else np.zeros((0, 2))


@njit(cache=True, nogil=True)
def _block(out, n, u_f, u_x, act, dec_f, dec_x, buf, bi, mvc, mix, log_gain, floor, z, zi,
           n_done, step, c_g, c_b, c_w):
    """One block of ``n`` samples into ``out``; ``act``, ``log_gain``, ``floor`` updated in place;
    returns ``(n_done, zi)``.

    Per sample and channel: activation ``u + (a0 − u)·exp(−k·dt/τ)`` (``dec``), source
    ``noise·sqrt(activation)·MVC``, crosstalk ``mix · sources``, then
    ``electrode·exp(log gain) + noise'·floor·MVC + baseline``. Every ``step`` samples (counted
    from the synthesiser's start) the drift takes a step with the deviates ``z[zi]``: log gains
    ``+= c_g·z``, floors ``+= c_b + c_w·z``, clipped to 0…1."""
    a_f, a_x = act[0], act[1]
    i = 0
    while i < n:
        g_f, g_x = math.exp(log_gain[0]), math.exp(log_gain[1])
        fl_f, fl_x = floor[0] * mvc[0], floor[1] * mvc[1]
        while i < n:
            r = bi + i
            s_f = buf[r, 0] * math.sqrt(u_f + (a_f - u_f) * dec_f[i]) * mvc[0]
            s_x = buf[r, 1] * math.sqrt(u_x + (a_x - u_x) * dec_x[i]) * mvc[1]
            e_f = s_f * mix[0, 0] + s_x * mix[0, 1]
            e_x = s_f * mix[1, 0] + s_x * mix[1, 1]
            out[i, 0] = e_f * g_f + buf[r, 2] * fl_f + buf[r, 4]
            out[i, 1] = e_x * g_x + buf[r, 3] * fl_x + buf[r, 5]
            i += 1
            n_done += 1
            if n_done % step == 0:
                log_gain[0] += c_g * z[zi, 0]
                log_gain[1] += c_g * z[zi, 1]
                for c in range(2):
                    f = floor[c] + (c_b + c_w * z[zi, 2 + c])
                    floor[c] = 0.0 if f < 0.0 else 1.0 if f > 1.0 else f
                zi += 1
                break
    act[0] = u_f + (a_f - u_f) * dec_f[n - 1]
    act[1] = u_x + (a_x - u_x) * dec_x[n - 1]
    return n_done, zi
