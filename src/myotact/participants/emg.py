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
same intents per chunk (all state — filters, activations, drift — is carried).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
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
        self.log_gain = np.zeros(2)
        self.drift_floor = np.zeros(2)      # fraction of MVC RMS
        self.t_s = 0.0

    # -- state ----------------------------------------------------------------------------
    @property
    def activation(self) -> np.ndarray:
        """Current muscle activations (flexor, extensor), 0..1."""
        return self._act.copy()

    #: drift is updated on a fixed grid of this many samples (100 ms at 1 kHz)
    DRIFT_STEP = 100

    def _advance_drift(self) -> None:
        dt_s = self.DRIFT_STEP * self.dt
        p = self.p
        z = self._rng_drift.standard_normal(4)
        self.log_gain += p.gain_walk_per_sqrt_h * np.sqrt(dt_s / 3600.0) * z[:2]
        self.drift_floor += (p.offset_bias_per_10min * dt_s / 600.0
                             + p.offset_walk_per_sqrt_10min * np.sqrt(dt_s / 600.0) * z[2:])
        np.clip(self.drift_floor, 0.0, 1.0, out=self.drift_floor)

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

    def _noise(self, n: int):
        """The next n samples of shaped unit noise (n, 4) and baseline noise (n, 2)."""
        parts = []
        need = n
        while need > 0:
            if self._bi >= self._buf.shape[0]:
                self._refill()
            j = min(self._buf.shape[0], self._bi + need)
            parts.append(self._buf[self._bi:j])
            need -= j - self._bi
            self._bi = j
        b = parts[0] if len(parts) == 1 else np.vstack(parts)
        return b[:, :4], b[:, 4:]

    def _activation_block(self, intent: np.ndarray, n: int) -> np.ndarray:
        """(n, 2) activations for intents held constant over the block (exact solution)."""
        a0 = self._act
        tau = np.where(intent >= a0, self.p.tau_on_s, self.p.tau_off_s)
        k = np.arange(1, n + 1)[:, None] * self.dt
        act = intent + (a0 - intent) * np.exp(-k / tau)
        self._act = act[-1].copy()
        return act

    def synthesise(self, intent_flexor: float, intent_extensor: float, n: int) -> np.ndarray:
        """The next ``n`` samples (V) of (flexor, extensor) electrode output."""
        intent = np.clip(np.array([intent_flexor, intent_extensor], dtype=float), 0.0, 1.0)
        if not np.all(np.isfinite(intent)):
            raise ValueError(f"intent {intent} is not finite")
        act = self._activation_block(intent, n)
        shaped, base = self._noise(n)
        src = shaped[:, :2] * np.sqrt(act) * self._mvc            # muscle sources
        elec = src @ self._mix.T                                   # crosstalk
        # drift: piecewise constant on the absolute DRIFT_STEP grid
        out = np.empty((n, 2))
        i = 0
        while i < n:
            to_next = self.DRIFT_STEP - (self._n_done % self.DRIFT_STEP)
            j = min(n, i + to_next)
            gain = np.exp(self.log_gain)
            floor = self.drift_floor * self._mvc
            out[i:j] = elec[i:j] * gain + shaped[i:j, 2:] * floor + base[i:j]
            self._n_done += j - i
            if self._n_done % self.DRIFT_STEP == 0:
                self._advance_drift()
            i = j
        self.t_s += n * self.dt
        return out

    def hold(self, intent_flexor: float, intent_extensor: float, duration_s: float,
             block: int = 10) -> np.ndarray:
        """Samples of holding an intent for ``duration_s`` (e.g. a calibration window)."""
        n = int(round(duration_s * self.fs))
        out = [self.synthesise(intent_flexor, intent_extensor, min(block, n - i))
               for i in range(0, n, block)]
        return np.concatenate(out) if out else np.zeros((0, 2))
