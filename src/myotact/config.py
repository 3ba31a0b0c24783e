"""The one immutable configuration of myotact, loaded from TOML and validated on load.

A :class:`Config` is a frozen tree of frozen section dataclasses. Each key is declared once with
:func:`key`: its default, unit, meaning and allowed range. From these declarations come the
loader's validation (a value out of range is a :class:`ConfigError` naming the key, the value
and the allowed range), ``myotact config`` (every key printed with its unit and meaning) and
:meth:`Config.to_toml`.

    cfg = Config.load("lab.toml")          # or Config.default()
    cfg.reflex.p_grasp_v
    cfg2 = cfg.replace(reflex={"k_per_v": 1.5})   # a new, validated Config

Sections other packages add (bench, participants, study, runtime) live here too, so that the
whole configuration of a run is one object that a recording can store as TOML.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

from myotact import textio

__all__ = ["Config", "ConfigError", "Condition", "StreamSpec", "key", "CONDITION_PRESETS"]


class ConfigError(ValueError):
    """A configuration file or value is wrong; the message names the key and what was expected."""


def _show(value: Any) -> str:
    """A value as a user wrote it: plain numbers (``0.097``, not ``np.float64(0.097)``)."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        try:
            value = value.item()        # numpy scalar -> Python scalar
        except (TypeError, ValueError):
            pass
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return repr(value)


def key(default: Any, unit: str, meaning: str, *, lo: float | None = None,
        hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
        choices: tuple | None = None) -> Any:
    """Declare a config key: its default, unit, meaning and allowed range.

    ``lo``/``hi`` bound numbers (and every element of a list of numbers); ``lo_open``/``hi_open``
    make the bound exclusive. ``choices`` restricts strings.
    """
    meta = dict(unit=unit, meaning=meaning, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                choices=choices)
    if isinstance(default, (list, tuple)):
        return field(default=tuple(default), metadata=meta)
    if dataclasses.is_dataclass(default):
        return field(default_factory=lambda d=default: d, metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class StreamSpec:
    """An LSL stream to resolve: its name and the source id it must carry."""

    name: str
    source_id: str


# ---------------------------------------------------------------------------------------------
# Sections of SYSTEM.md §9
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class EmgConfig:
    envelope: bool = key(True, "-", "true: inputs are raw sEMG and the controller computes the "
                         "envelope; false: inputs are already envelopes")
    bandpass_hz: tuple = key((20.0, 450.0), "Hz", "band-pass edges (4th-order Butterworth)",
                             lo=0.0, lo_open=True, hi=500.0, hi_open=True)
    notch_hz: float = key(0.0, "Hz", "mains notch frequency; 0 = off", lo=0.0, hi=499.0)
    notch_q: float = key(30.0, "1", "quality factor of the notch (centre / -3 dB bandwidth)",
                         lo=0.5, hi=1000.0)
    lowpass_hz: float = key(5.0, "Hz", "envelope low-pass cutoff (2nd-order Butterworth)",
                            lo=0.0, lo_open=True, hi=500.0, hi_open=True)


#: Range of the calibration values, V: the controller's input limit
#: (myotact.control.pressure.INPUT_LIMIT_V); an envelope beyond it is a fault tick.
_CAL_V = dict(lo=-1000.0, hi=1000.0)


@dataclass(frozen=True)
class CalibrationConfig:
    offset_flexor: float = key(0.0, "V", "flexor offset, added to the envelope (−mean at rest)",
                               **_CAL_V)
    offset_extensor: float = key(0.0, "V", "extensor offset, added to the envelope", **_CAL_V)
    lower_flexor: float = key(0.0, "V", "flexor lower threshold (S_f = 0 at or below)", **_CAL_V)
    upper_flexor: float = key(1.0, "V", "flexor upper threshold (S_f = 1 at or above)", **_CAL_V)
    lower_extensor: float = key(0.0, "V", "extensor lower threshold", **_CAL_V)
    upper_extensor: float = key(1.0, "V", "extensor upper threshold", **_CAL_V)
    window_s: float = key(5.0, "s", "length of each calibration recording (rest, flexion MVC, "
                          "extension MVC)", lo=0.1, hi=60.0)
    settle_s: float = key(0.5, "s", "start of each raw calibration window discarded while the "
                          "envelope filter settles (emg.envelope = true only)", lo=0.0, hi=10.0)
    rezero_s: float = key(1.0, "s", "length of the rest window of a re-zero (offsets only)",
                          lo=0.05, hi=60.0)


@dataclass(frozen=True)
class ContactConfig:
    v_lo: float = key(0.5, "V", "strip voltage at s = 0 (palmar proximal end)", lo=0.0, hi=5.0)
    v_hi: float = key(4.5, "V", "strip voltage at s = 1 (dorsal proximal end)", lo=0.0, hi=5.0)
    threshold_v: float = key(0.25, "V", "contact detected at or above this voltage",
                             lo=0.0, lo_open=True, hi=5.0)
    s_tip: float = key(0.5, "1", "strip coordinate of the fingertip", lo=0.0, lo_open=True,
                       hi=1.0, hi_open=True)


@dataclass(frozen=True)
class PressureConfig:
    lowpass_hz: float = key(30.0, "Hz", "low-pass of the pressure for slip detection (2nd-order, "
                            "critically damped, -3 dB here); 0 = off", lo=0.0, hi=300.0)


@dataclass(frozen=True)
class FeedbackConfig:
    amplitude_a: float = key(0.5, "A", "peak tactor current A of eq. 3", lo=0.0, hi=1.0)
    carrier_hz: float = key(250.0, "Hz", "carrier frequency without a grasp",
                            lo=0.0, lo_open=True, hi=1000.0)
    grasp_hz: float = key(150.0, "Hz", "carrier frequency reached during a grasp",
                          lo=0.0, lo_open=True, hi=1000.0)
    sweep_s: float = key(2.0, "s", "duration of the carrier sweep after grasp onset",
                         lo=0.0, lo_open=True, hi=60.0)
    pulse_hz: float = key(4.75, "Hz", "palmar pulsing: E(t) = |sin(2π·pulse_hz·t)|",
                          lo=0.0, lo_open=True, hi=100.0)
    peak_limit_a: float = key(0.5, "A", "safety clamp of the rendered current's peak",
                              lo=0.0, lo_open=True, hi=2.0)
    rms_limit_a: float = key(0.25, "A", "safety limit of the rendered current's running rms "
                             "(C2 rated about 0.25 A rms at 250 Hz)", lo=0.0, lo_open=True, hi=2.0)
    rms_window_s: float = key(1.0, "s", "window of the running rms limit", lo=0.001, hi=60.0)
    render_hz: float = key(8000.0, "Hz", "sample rate of the synthesised tactor current, a "
                           "whole multiple of the 1 kHz tick", lo=1000.0, hi=192000.0)


@dataclass(frozen=True)
class ReflexConfig:
    """Over-grasp and anti-slip reflexes. Defaults chosen with the agreed pressure curve
    ``p = 5 V·1 kΩ/(1 kΩ + 10 kΩ·(F/1 N)^−1)`` (1 V ↔ 2.5 N, 1.67 V ↔ 5 N); see docs/control.md
    and ``myotact suggest-reflex`` for deriving them from a recording."""

    p_grasp_v: float = key(1.0, "V", "p_g: grasp when pressure ≥ this (1 V ≈ 2.5 N, 4× the "
                           "0.61 N that holds the 100 g cylinder)", lo=0.0, lo_open=True, hi=5.0)
    k_per_v: float = key(1.0, "1/V", "K: over-grasp gain, u_c ← u_c·exp(−K·p) (closing at 37 % "
                         "at p_g, 8 % at 10 N)", lo=0.0, hi=100.0)
    q_fast_v_per_s: float = key(-20.0, "V/s", "q_fs: fast slip when dp_f/dt ≤ this (negative; "
                                "−20 V/s: half of a 5 N grip lost in 33 ms)",
                                lo=-1e6, hi=0.0, hi_open=True)
    p_slow_v: float = key(-0.3, "V", "p_ss: slow slip when p_f(t) − p_f(t − window) < this "
                          "(negative; −0.3 V ≈ 2.5 N → 1.6 N)", lo=-5.0, hi=0.0, hi_open=True)
    slow_window_s: float = key(0.5, "s", "slow-slip comparison window", lo=0.002, hi=10.0)
    fast_pulse_s: float = key(0.060, "s", "closing pulse after a fast slip", lo=0.0, hi=1.0)
    slow_pulse_s: float = key(0.030, "s", "closing pulse after a slow slip", lo=0.0, hi=1.0)
    refractory_s: float = key(0.1, "s", "minimum time between two slip detections",
                              lo=0.0, hi=10.0)


@dataclass(frozen=True)
class LslConfig:
    emg: StreamSpec = key(StreamSpec("myotact.emg", "myotact-emg"), "-",
                          "sEMG inlet (2 channels: flexor, extensor)")
    pressure: StreamSpec = key(StreamSpec("myotact.pressure", "myotact-pressure"), "-",
                               "pressure inlet (1 channel, V)")
    contact: StreamSpec = key(StreamSpec("myotact.contact", "myotact-contact"), "-",
                              "contact-location inlet (1 channel, V)")
    stall_s: float = key(0.020, "s", "watchdog: an input silent this long stops motor and tactor",
                         lo=0.001, hi=10.0)
    # --- runtime additions (myotact.runtime, myotact.devices.lsl) ---
    motor: StreamSpec = key(StreamSpec("myotact.motor", "myotact-motor"), "-",
                            "motor outlet (3 channels: u_close, u_open, motor)")
    tactor: StreamSpec = key(StreamSpec("myotact.tactor", "myotact-tactor"), "-",
                             "tactor outlet (3 channels: amp A, hz, env)")
    markers: StreamSpec = key(StreamSpec("myotact.markers", "myotact-markers"), "-",
                              "marker outlet (trial start/stop, slip, re-zero, watchdog)")
    commands: StreamSpec = key(StreamSpec("myotact.commands", "myotact-commands"), "-",
                               "optional marker inlet of experimenter commands: trial_start, "
                               "trial_stop, rezero, quit")
    resolve_timeout_s: float = key(10.0, "s", "how long to look for the input streams at start "
                                   "(and to wait for their first samples)",
                                   lo=0.01, hi=600.0)
    resolve_scope: str = key("machine", "-", "liblsl multicast ResolveScope: machine = this "
                             "computer only", choices=("machine", "link", "site", "organization",
                                                       "global"))
    known_peers: str = key("", "-", "comma-separated hosts queried by unicast (liblsl [lab] "
                           "KnownPeers); empty = none")
    liblsl_log_level: int = key(-2, "-", "liblsl log level (0 info, -1 warning, -2 error, "
                                "-3 fatal only)", lo=-9, hi=9)


# ---------------------------------------------------------------------------------------------
# Sections owned by the other layers. Each layer adds its keys to its own dataclass below.
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class BenchConfig:
    """Keys of the MuJoCo bench (myotact.bench)."""

    # --- bench keys ---
    # hand and arm (SensorHand Speed-like; docs/bench.md)
    finger_speed_m_s: float = key(0.30, "m/s", "fingertip speed at full motor command "
                                  "(motor = ±1)", lo=0.0, lo_open=True, hi=2.0)
    grip_force_max_n: float = key(100.0, "N", "grip force at motor stall, at the nominal lever "
                                  "grip_lever_m", lo=0.0, lo_open=True, hi=500.0)
    grip_lever_m: float = key(0.12, "m", "effective lever converting grip_force_max_n to the "
                              "motor's stall torque (finger lever plus the coupled thumb's)",
                              lo=0.01, hi=0.5)
    stall_travel_rad: float = key(0.40, "rad", "set-point lead over the finger angle at which "
                                  "the motor reaches its stall torque (grip stiffness; also the "
                                  "wind-up limit)", lo=0.001, hi=1.0)
    proportional_grip: bool = key(True, "-", "true: the motor stalls at a torque ∝ the command "
                                  "(a DC motor at stall; grip force stops rising at command × "
                                  "grip_force_max_n, the SensorHand Speed's proportional grip); "
                                  "false: the grip keeps rising to the maximum while closing "
                                  "continues")
    counterweight_fraction: float = key(0.8, "1", "share of the hand's weight carried by the "
                                        "counterweight (400 g of 500 g)", lo=0.0, hi=1.0)
    wrist_weld_timeconst_s: float = key(0.02, "s", "time constant of the soft weld of the hand to "
                                        "the arm's target pose (larger = softer wrist)",
                                        lo=0.002, hi=1.0)
    wrist_force_max_n: float = key(40.0, "N", "most force the arm exerts through the wrist on "
                                   "what the hand meets (the arm yields beyond it; 0 = no limit; "
                                   "assumption: a firm push of a hand-held tool)", lo=0.0, hi=1000.0)
    # contact physics
    pad_friction: float = key(0.8, "1", "sliding friction of the finger and thumb pads (silicone "
                              "over fabric on aluminium)", lo=0.0, lo_open=True, hi=3.0)
    pad_timeconst_s: float = key(0.005, "s", "MuJoCo solref time constant of the pad contacts "
                                 "(their stiffness: silicone pads over fabric)", lo=0.001, hi=0.1)
    pad_indent_m: float = key(0.004, "m", "MuJoCo solimp width of the pad contacts: the "
                              "indentation over which the pads stiffen (the silicone's give; "
                              "with it a squeeze at the fingertips turns the contact normals "
                              "distally and pushes the object out)", lo=0.0001, hi=0.02)
    bin_friction: float = key(0.4, "1", "sliding friction of the bins", lo=0.0, hi=3.0)
    object_friction: float = key(0.5, "1", "sliding friction of the cylinder against the bins "
                                 "and plate (the pads' friction wins against the hand)",
                                 lo=0.0, hi=3.0)
    object_mass_kg: float = key(0.1018, "kg", "mass of the aluminium cylinder (2700 kg/m³ · "
                                "π·0.01²·0.12 m³)", lo=0.005, hi=2.0)
    impratio: float = key(10.0, "1", "MuJoCo impratio: frictional/normal impedance ratio "
                          "(removes grasp creep at no cost)", lo=1.0, hi=100.0)
    noslip_iterations: int = key(0, "1", "MuJoCo noslip iterations (0 = off; 3 also removes "
                                 "creep, about 15 % slower)", lo=0, hi=50)
    object_jitter_m: float = key(0.002, "m", "SD of the experimenter's placement of the object "
                                 "in the start bin (drawn from the seed at reset)", lo=0.0, hi=0.01)
    # thumb pressure sensor: divider V = supply·R_ref/(R_ref + R_s), R_s = min(R_open, R_1N·F^-α)
    supply_v: float = key(5.0, "V", "divider supply voltage", lo=0.0, lo_open=True, hi=24.0)
    r_ref_ohm: float = key(1000.0, "Ohm", "divider reference resistor", lo=1.0, hi=1e7)
    r_open_ohm: float = key(1e6, "Ohm", "sensor resistance without load", lo=1.0, hi=1e9)
    r_1n_ohm: float = key(1e4, "Ohm", "sensor resistance at 1 N", lo=1.0, hi=1e9)
    pressure_alpha: float = key(1.0, "1", "power-law exponent of R_s(F)", lo=0.05, hi=5.0)
    pressure_noise_v: float = key(0.004, "V", "SD of the pressure signal's white noise",
                                  lo=0.0, hi=1.0)
    pressure_tau_s: float = key(0.005, "s", "the fabric stack's response: the sensor reads the "
                                "pad force through a first-order lag of this time constant "
                                "(10–90 % in 11 ms; textile piezoresistive sensors respond in "
                                "12–40 ms); 0 = instantaneous", lo=0.0, hi=1.0)
    pressure_tau_fall_s: float = key(0.006, "s", "the fabric's first-order lag while unloading "
                                     "(recovery 13 ms 10–90 %: Su et al. 2024)", lo=0.0, hi=1.0)
    pressure_hysteresis: float = key(0.10, "1", "play-type hysteresis: unloading, the sensor "
                                     "reads up to this fraction above the force (FSR 400 "
                                     "datasheet: +10 %; textile sensors 3–25 %)", lo=0.0, hi=1.0)
    pressure_creep_per_decade: float = key(0.03, "1", "creep under a sustained load: the reading "
                                           "rises by this fraction per decade of loaded time "
                                           "(FSR 400 datasheet: < 5 % per log10(time))",
                                           lo=0.0, hi=0.5)
    pressure_creep_t0_s: float = key(1.0, "s", "time scale of the creep law "
                                     "1 + c·log10(1 + t_loaded / t0)", lo=0.001, hi=1000.0)
    # contact-location strip
    strip_min_force_n: float = key(0.05, "N", "force that closes the strip's air gap; less reads "
                                   "as no contact (0 V)", lo=0.0, hi=10.0)
    contact_noise_v: float = key(0.004, "V", "SD of the contact signal's white noise (while "
                                 "touched)", lo=0.0, hi=1.0)
    # acquisition
    adc_bits: int = key(12, "bit", "ADC resolution; 0 = no quantisation", lo=0, hi=24)
    adc_lo_v: float = key(0.0, "V", "ADC input range, low end", lo=-10.0, hi=10.0)
    adc_hi_v: float = key(5.0, "V", "ADC input range, high end", lo=-10.0, hi=10.0)
    # failure injection (a study's failed-sensor case): a failed sensor reads 0 V, like an open
    # circuit pulled down
    pressure_failed: bool = key(False, "-", "the thumb pressure sensor is broken (reads 0 V)")
    contact_failed: bool = key(False, "-", "the contact-location strip is broken (reads 0 V)")


@dataclass(frozen=True)
class ParticipantsConfig:
    """Keys of the simulated participants and their population model (myotact.participants).

    Sources of every default: docs/participants.md and shared/reference/participant-model.md.
    """

    # --- participants keys ---
    # sEMG (myotact.participants.emg)
    mvc_median_v: float = key(0.5, "V", "median raw sEMG RMS at MVC, amplifier output "
                              "(0.5 mV × 1000 gain)", lo=0.0, lo_open=True, hi=10.0)
    mvc_sigma_log: float = key(0.5, "1", "between-subject σ of log MVC amplitude (lognormal)",
                               lo=0.0, hi=3.0)
    crosstalk_lo: float = key(0.10, "1", "crosstalk: antagonist electrode reads this fraction "
                              "of the agonist source (uniform lo..hi)", lo=0.0, hi=1.0)
    crosstalk_hi: float = key(0.30, "1", "crosstalk, upper end of the uniform draw", lo=0.0, hi=1.0)
    coactivation: float = key(0.03, "1", "antagonist activation during an agonist MVC",
                              lo=0.0, hi=0.5)
    baseline_rms_v: float = key(0.003, "V", "baseline noise RMS at the amplifier output "
                                "(3 µV × 1000)", lo=0.0, hi=1.0)
    tau_on_s: float = key(0.020, "s", "activation time constant, onset", lo=0.001, hi=1.0)
    tau_off_s: float = key(0.060, "s", "activation time constant, offset (slower)",
                           lo=0.001, hi=1.0)
    gain_walk_per_sqrt_h: float = key(0.12, "1/sqrt(h)", "electrode gain random walk, σ of log "
                                      "gain per √h", lo=0.0, hi=5.0)
    offset_walk_per_sqrt_10min: float = key(0.02, "1/sqrt(10 min)", "drift noise floor random "
                                            "walk, fraction of MVC RMS per √(10 min)",
                                            lo=0.0, hi=1.0)
    offset_bias_per_10min: float = key(0.015, "1/(10 min)", "mean growth of the drift floor, "
                                       "fraction of MVC RMS per 10 min", lo=0.0, hi=1.0)
    drift_sigma_log: float = key(0.45, "1", "between-subject σ of log drift rate (the "
                                 "published 1–3 % MVC per 10 min is its central 80 %)",
                                 lo=0.0, hi=3.0)
    drift_max_sd: float = key(2.0, "1", "the log drift rate's draw is truncated at ± this many σ "
                              "(no participant drifts far outside the published range)",
                              lo=0.0, hi=10.0)
    mvc_person_var_frac: float = key(0.85, "1", "share of the log MVC amplitude's variance that "
                                     "is the person's (skin, fat), common to both electrodes",
                                     lo=0.0, hi=1.0)
    mvc_site_var_frac: float = key(0.15, "1", "share that is each electrode site's own (the two "
                                   "shares sum to 1)", lo=0.0, hi=1.0)
    # vibrotactile perception (myotact.participants.perception)
    threshold_db_mean: float = key(-30.0, "dB", "detection threshold, dB re 0.5 A",
                                   lo=-80.0, hi=20.0)
    threshold_db_sd: float = key(5.0, "dB", "between-subject SD of the threshold", lo=0.0, hi=30.0)
    p_non_perceiver: float = key(0.10, "1", "probability a participant cannot feel the tactor",
                                 lo=0.0, hi=1.0)
    exclude_non_perceivers: bool = key(True, "-", "draw_cohort screens every recruit with the "
                                       "tactor and replaces those who cannot feel it, whatever "
                                       "their group will be (the paper excluded its one)")
    jnd_db_lo: float = key(2.5, "dB", "intensity JND on the upper arm (uniform lo..hi)",
                           lo=0.1, hi=20.0)
    jnd_db_hi: float = key(3.5, "dB", "intensity JND, upper end", lo=0.1, hi=20.0)
    weber_freq_lo: float = key(0.25, "1", "frequency Weber fraction on the arm (uniform lo..hi)",
                               lo=0.01, hi=2.0)
    weber_freq_hi: float = key(0.35, "1", "frequency Weber fraction, upper end", lo=0.01, hi=2.0)
    reaction_s_mean: float = key(0.40, "s", "reaction time to a cue on the upper arm under a "
                                 "concurrent task", lo=0.05, hi=3.0)
    reaction_s_sd: float = key(0.05, "s", "between-subject SD of the reaction time",
                               lo=0.0, hi=1.0)
    learn_r0_lo: float = key(0.50, "1", "learning curve start r0 (uniform lo..hi)", lo=0.0, hi=1.0)
    learn_r0_hi: float = key(0.60, "1", "learning curve start, upper end", lo=0.0, hi=1.0)
    learn_rinf: float = key(0.90, "1", "learning curve asymptote r∞", lo=0.0, hi=1.0)
    learn_tau_lo: float = key(10.0, "trials", "learning time constant τ (uniform lo..hi)",
                              lo=0.1, hi=1000.0)
    learn_tau_hi: float = key(30.0, "trials", "learning time constant, upper end",
                              lo=0.1, hi=1000.0)
    p_stall_detect: float = key(0.95, "1", "probability the motor stall/sound is noticed when "
                                "closing on something", lo=0.0, hi=1.0)
    stall_delay_s: float = key(0.22, "s", "mean delay of noticing the stall (150–300 ms)",
                               lo=0.0, hi=2.0)
    wrist_force_n: float = key(1.5, "N", "mean force felt at the wrist as 'pushing on something'",
                               lo=0.0, lo_open=True, hi=100.0)
    wrist_force_sd_n: float = key(0.5, "N", "between-subject and trial-to-trial SD of that "
                                  "threshold", lo=0.0, hi=100.0)
    wrist_force_min_n: float = key(0.3, "N", "floor of the drawn wrist-push threshold",
                                   lo=0.0, hi=100.0)
    wrist_delay_s: float = key(0.18, "s", "delay of noticing a push (or its end) at the wrist",
                               lo=0.0, hi=2.0)
    push_release_frac: float = key(0.5, "1", "a push has ended once the change of load is below "
                                   "this fraction of the threshold", lo=0.0, hi=1.0)
    load_adapt_per_period: float = key(0.01, "1/period", "fraction of the change of load the "
                                       "felt 'normal' load adapts by per policy period (≈ 1 s "
                                       "at 10 ms)", lo=0.0, hi=1.0)
    load_adapt_pushed_per_period: float = key(0.002, "1/period", "the same while a push is "
                                              "felt", lo=0.0, hi=1.0)
    stall_delay_jitter: float = key(0.3, "1", "each noticed stall's delay is stall_delay_s × "
                                    "uniform(1 − this, 1 + this)", lo=0.0, hi=1.0)
    side_window_s: float = key(0.35, "s", "a vibration is integrated this long before its side "
                               "(palmar/dorsal) is decided", lo=0.0, hi=5.0)
    p_side_max: float = key(0.95, "1", "asymptotic p(correct side) of a strong, long cue after "
                            "training", lo=0.5, hi=1.0)
    side_full_sl_db: float = key(10.0, "dB", "sensation level from which the side cue is at "
                                 "full strength (weaker cues tend to chance)", lo=0.1, hi=60.0)
    side_full_s: float = key(0.3, "s", "cue duration from which the side cue is at full "
                             "strength", lo=0.001, hi=5.0)
    pulsing_depth: float = key(0.5, "1", "envelope modulation over the side window above which "
                               "the vibration is felt as pulsing (palmar)", lo=0.0, hi=1.0)
    off_hold_s: float = key(0.2, "s", "silence that means the vibration stopped (longer than "
                            "a pulse gap)", lo=0.0, hi=5.0)
    sweep_need_sigma_log: float = key(0.3, "1", "per vibration, σ of log of the frequency change "
                                      "needed to notice the grasp sweep", lo=0.0, hi=3.0)
    intensity_smoothing: float = key(0.1, "1/period", "weight of the current amplitude in the "
                                     "felt intensity's running average, per policy period",
                                     lo=0.0, lo_open=True, hi=1.0)
    location_reread_s: float = key(0.5, "s", "a held contact's location is re-read from the "
                                   "intensity this often", lo=0.01, hi=60.0)
    non_perceiver_threshold_db: float = key(20.0, "dB", "detection threshold of a participant "
                                            "who cannot feel the tactor (above any drive)",
                                            lo=-80.0, hi=100.0)
    reaction_s_min: float = key(0.15, "s", "floor of the drawn reaction time", lo=0.0, hi=3.0)
    # reaching without vision (myotact.participants.policy)
    reach_bias_mean_m: float = key(-0.02, "m", "constant error along the reach (undershoot)",
                                   lo=-0.2, hi=0.2)
    reach_bias_sd_m: float = key(0.015, "m", "between-subject SD of the constant error",
                                 lo=0.0, hi=0.2)
    reach_bias_lateral_frac: float = key(0.5, "1", "between-subject SD of the sideways constant "
                                         "error, as a fraction of reach_bias_sd_m", lo=0.0,
                                         hi=10.0)
    reach_sd_along_frac: float = key(0.07, "1", "variable error along the reach, fraction of "
                                     "the reach distance", lo=0.0, hi=1.0)
    reach_sd_lateral_deg: float = key(2.5, "deg", "variable sideways error of the reach "
                                      "direction", lo=0.0, hi=45.0)
    reach_sd_yaw_deg: float = key(4.0, "deg", "variable error of the wrist orientation",
                                  lo=0.0, hi=90.0)
    place_sd_m: float = key(0.007, "m", "variable error of the remembered end-bin position",
                            lo=0.0, hi=0.2)
    skill_sigma_log: float = key(0.3, "1", "between-subject σ of log skill (speeds, "
                                 "search step)", lo=0.0, hi=3.0)
    reach_speed_m_s: float = key(0.25, "m/s", "mean speed of the memory-guided reach",
                                 lo=0.01, hi=5.0)
    approach_speed_m_s: float = key(0.05, "m/s", "speed of the final approach by touch",
                                    lo=0.001, hi=1.0)
    explore_speed_m_s: float = key(0.10, "m/s", "mean speed of the short moves near the object: "
                                   "finger taps, back-offs, reaches between search positions "
                                   "(assumption: twice approach_speed_m_s)", lo=0.001, hi=2.0)
    transport_speed_m_s: float = key(0.12, "m/s", "speed of lifting and transport without vision",
                                     lo=0.001, hi=5.0)
    close_s_mean: float = key(0.6, "1", "normalised closing command S_f the participant aims for",
                              lo=0.0, hi=1.0)
    close_s_sd: float = key(0.15, "1", "between-subject SD of that aim", lo=0.0, hi=1.0)
    close_s_min: float = key(0.2, "1", "the drawn aim is clipped to close_s_min … close_s_max",
                             lo=0.0, hi=1.0)
    close_s_max: float = key(1.0, "1", "upper clip of the drawn aim", lo=0.0, hi=1.2)
    command_s_max: float = key(1.2, "1", "the largest normalised command a person aims for "
                               "(what the calibration's upper threshold maps to is 1)",
                               lo=0.0, lo_open=True, hi=10.0)
    x_good: float = key(0.75, "1", "the felt contact location (0 base … 1 tip) the person "
                        "learns as a good grasp in practice", lo=0.0, hi=1.0)
    over_walls_far_m: float = key(0.08, "m", "a reach longer than this horizontally, starting "
                                  "low, first lifts the hand over the bin walls", lo=0.0,
                                  hi=1.0)
    over_walls_clear_m: float = key(0.08, "m", "… by this much above the higher end (a low start "
                                    "is below half of it above the goal)", lo=0.0, hi=1.0)
    close_hold_s: float = key(0.15, "s", "keeps squeezing this long after perceiving the stall",
                              lo=0.0, hi=5.0)
    command_cv: float = key(0.15, "1", "signal-dependent noise of the intended activation "
                            "(coefficient of variation)", lo=0.0, hi=2.0)
    # the observer (myotact.participants.policy): belief, decisions, exploration, learning
    proprio_sd_m: float = key(0.009, "m", "proprioceptive error of the felt wrist position, "
                              "horizontal SD per trial (participant-model.md: ~0.9 cm)",
                              lo=0.0, hi=0.1)
    proprio_sd_z_frac: float = key(0.5, "1", "vertical proprioceptive SD as a fraction of the "
                                   "horizontal one (assumption)", lo=0.0, hi=2.0)
    motor_endpoint_cv: float = key(0.03, "1", "signal-dependent endpoint noise of every "
                                   "wrist movement: SD per axis ÷ movement distance (Harris & "
                                   "Wolpert 1998; assumption for the size)", lo=0.0, hi=1.0)
    travel_noise: float = key(0.2, "1", "CV of the finger travel estimated by ear (duration of "
                              "the motor sound × speed): per closure, the gain of the heard "
                              "finger speed is 1 + travel_noise·z (assumption)", lo=0.0, hi=2.0)
    heard_gain_min: float = key(0.1, "1", "floor of the closure's heard-speed gain "
                                "1 + travel_noise·z (a motor is never heard as still while it "
                                "runs; assumption)", lo=0.0, lo_open=True, hi=1.0)
    heard_speed_cv: float = key(0.1, "1", "per policy period, the SD of the heard finger speed "
                                "÷ the speed (the motor's sound; between the pitch JND of a "
                                "tone, ≈ 1 %, and the loudness JND of a noise, ≈ 1 dB or 12 %; "
                                "assumption)", lo=0.0, hi=2.0)
    travel_hold_m: float = key(0.043, "m", "heard finger travel of a closure on the cylinder "
                               "(bench measurement, issue 19)", lo=0.0, lo_open=True, hi=0.5)
    travel_empty_m: float = key(0.061, "m", "heard finger travel of a closure on nothing "
                                "(bench measurement, issue 19)", lo=0.0, lo_open=True, hi=0.5)
    hold_prior: float = key(0.5, "1", "prior belief that a closure holds the object, before "
                            "its cues (assumption)", lo=0.01, hi=0.99)
    criterion_lo: float = key(0.35, "1", "decision criterion: the object is taken as held when "
                              "the belief exceeds it, and as lost when it falls below "
                              "(per participant, uniform lo..hi; assumption)", lo=0.01, hi=0.99)
    criterion_hi: float = key(0.65, "1", "upper end of the criterion's draw", lo=0.01, hi=0.99)
    p_vibration_held: float = key(0.95, "1", "how often a vibration accompanies a closure that "
                                  "holds, as a person learns it (assumption)", lo=0.01, hi=0.99)
    p_vibration_empty: float = key(0.10, "1", "how often a vibration accompanies a closure on "
                                   "nothing (assumption)", lo=0.01, hi=0.99)
    p_dorsal_held: float = key(0.05, "1", "how often the vibration of a closure that holds is "
                               "felt as dorsal (assumption)", lo=0.001, hi=0.99)
    p_dorsal_empty: float = key(0.70, "1", "how often that of an empty closure is (fingers "
                                "closing past the object touch it with their backs; "
                                "assumption)", lo=0.001, hi=0.99)
    cue_trust_n0: float = key(2.0, "closures", "prior count of the tactor's learned meaning: "
                              "trust = felt ÷ (felt + silent + n0) over the closures taken as "
                              "held so far (Stepp et al. 2012: a cue's use is learned; n0 an "
                              "assumption)", lo=0.0, lo_open=True, hi=1000.0)
    miss_likelihood: float = key(0.6, "1", "chance that a search of the right place finds "
                                 "nothing (the belief over where the object is; assumption)",
                                 lo=0.0, hi=0.99)
    explore_taps_lo: int = key(3, "1", "lateral finger taps to locate the object after each "
                               "approach, before closing (per participant, uniform integer lo..hi; "
                               "van Polanen et al. 2014: serial touching; assumption)",
                               lo=0, hi=50)
    explore_taps_hi: int = key(10, "1", "upper end of the taps' draw", lo=0, hi=50)
    tap_distance_cv: float = key(0.15, "1", "CV of the distance a tap moved before it touched, as "
                                 "the person feels it (proprioception of a movement's "
                                 "extent; assumption)", lo=0.0, hi=2.0)
    tap_hold_m: float = key(0.039, "m", "from the good grasp pose, the fingers' palmar face "
                            "touches the cylinder after this much sideways motion toward the "
                            "thumb's side (bench measurement 2026-12-18; 3.5 cm 2 cm deeper, "
                            "5.5 cm 2 cm shallower)", lo=0.0, lo_open=True, hi=0.2)
    tap_centre_min_m: float = key(0.005, "m", "touches felt within this of a tap's start are left "
                                  "out of the centring (the approach's own contact), and the "
                                  "taps move the hand before closing only by more than this "
                                  "(assumption)", lo=0.0, hi=0.1)
    sweep_m: float = key(0.0, "m", "a sweep (the open hand moved sideways toward the "
                         "fingers' side, after taps that located nothing or a first tap that "
                         "says nothing is between) goes this far from the tap's home; 0: no "
                         "sweeps (in the paper's bins a sweep meets the bin's wall, "
                         "docs/participants.md)", lo=0.0, hi=0.3)
    thumb_width_m: float = key(0.017, "m", "the thumb's width across the grasp (the hand "
                               "model's thumb pad, 2 × 8.5 mm): the thumb's back meets an "
                               "object beyond the thumb this much plus its diameter before the "
                               "good grasp pose", lo=0.0, hi=0.1)
    finger_width_m: float = key(0.015, "m", "the fingers' width across the grasp (the hand "
                                "model's finger pads, 2 × 7.5 mm)", lo=0.0, hi=0.1)
    tap_push_m: float = key(0.004, "m", "a tap (the open hand moved sideways toward the "
                            "thumb's side) goes this far past the fingers' closing travel onto "
                            "the object, travel_hold_m (assumption)", lo=0.0, hi=0.05)
    aim_prior_sd_m: float = key(0.015, "m", "initial uncertainty of the learned aim "
                                "(= reach_bias_sd_m: what practice leaves unknown)", lo=0.0,
                                lo_open=True, hi=0.2)
    aim_process_sd_m: float = key(0.003, "m", "trial-to-trial random walk of the aim's state "
                                  "(state-space learning; assumption)", lo=0.0, hi=0.1)
    lesson_window_sd_m: float = key(0.010, "m", "SD of where the object sits in a grasp that "
                                    "held, as the stall alone tells it (the grasp window, 1.5 "
                                    "cm short of to 2 cm past the practised pose: bench)",
                                    lo=0.0, lo_open=True, hi=0.2)
    lesson_max_m: float = key(0.08, "m", "a lesson farther than this from the belief is not "
                              "the same object position and teaches nothing (assumption)",
                              lo=0.0, lo_open=True, hi=1.0)
    start_delay_lo_s: float = key(0.3, "s", "delay before the first reach (uniform lo..hi; "
                                  "assumption)", lo=0.0, hi=10.0)
    start_delay_hi_s: float = key(0.8, "s", "upper end of that delay", lo=0.0, hi=10.0)
    back_off_m: float = key(0.05, "m", "pre-grasp distance before the approach (assumption)",
                            lo=0.0, hi=0.3)
    overshoot_m: float = key(0.015, "m", "the approach goes this far past the believed grasp "
                             "point (assumption)", lo=0.0, hi=0.1)
    reach_sd_height_m: float = key(0.008, "m", "variable error of the reach's height "
                                   "(assumption)", lo=0.0, hi=0.1)
    release_sd_m: float = key(0.006, "m", "error of the remembered place where the object was "
                              "let go (proprioceptive memory, participant-model.md)", lo=0.0,
                              hi=0.1)
    lift_m: float = key(0.10, "m", "lift height before the transport (assumption)", lo=0.0,
                        lo_open=True, hi=0.5)
    open_s: float = key(0.7, "1", "normalised opening command S_x aimed for (assumption)",
                        lo=0.0, hi=1.0)
    open_time_s: float = key(0.9, "s", "an intended opening lasts this long (assumption)",
                             lo=0.0, hi=10.0)
    close_hold_sd_log: float = key(0.4, "1", "between-subject σ of log close_hold_s", lo=0.0,
                                   hi=3.0)
    close_give_up_s: float = key(4.0, "s", "a closing with nothing noticed ends after this "
                                 "(assumption)", lo=0.1, hi=60.0)
    search_step_m: float = key(0.015, "m", "step of the search pattern after an empty closure, "
                               "× √skill (assumption)", lo=0.0, lo_open=True, hi=0.1)
    search_max: int = key(30, "1", "search positions before the reach is made afresh",
                          lo=1, hi=1000)
    x_deeper: float = key(0.10, "1", "a felt location this far distal of the good one "
                          "(0..1 along the fingers) makes the participant grasp deeper",
                          lo=0.0, hi=1.0)
    x_tolerance: float = key(0.6, "1", "a felt location this far proximal makes them grasp "
                             "shallower", lo=0.0, hi=1.0)
    max_adjust: int = key(3, "1", "re-grasps after a felt poor location, per attempt",
                          lo=0, hi=100)
    wait_s: float = key(2.0, "s", "after a release, wait this long for the experimenter to "
                        "end the trial (assumption)", lo=0.0, hi=60.0)
    look_away_boost: float = key(2.0, "1", "glance rate × this after a failed attempt "
                                 "(participant-model.md: glances more likely after failures)",
                                 lo=0.0, hi=100.0)
    look_away_boost_s: float = key(2.0, "s", "… for this long", lo=0.0, hi=60.0)
    # monitors of a hand that does not obey (drift, twitches, unanswered effort)
    twitch_speed_m_s: float = key(0.02, "m/s", "an open, idle hand heard closing faster than this "
                                  "is twitching", lo=0.0, hi=1.0)
    drift_speed_m_s: float = key(0.01, "m/s", "fingers heard moving faster than this without "
                                 "intent count as misbehaving", lo=0.0, hi=1.0)
    misbehave_decay: float = key(0.5, "s/s", "the misbehaving time decays by this per second "
                                 "the hand behaves", lo=0.0, hi=100.0)
    unintended_decay_m_s: float = key(0.01, "m/s", "the unintended travel decays by this per "
                                      "second", lo=0.0, hi=1.0)
    effort_closed_m: float = key(0.02, "m", "an opening is unanswered only if the hand had "
                                 "closed at least this far", lo=0.0, hi=0.2)
    opening_heard_m: float = key(0.005, "m", "finger travel heard opening that answers an "
                                 "opening", lo=0.0, hi=0.2)
    opening_grace_s: float = key(0.4, "s", "an opening's first this long is not yet "
                                 "unanswered (the envelope and motor need it)", lo=0.0, hi=10.0)
    misbehave_s: float = key(0.6, "s", "fingers heard moving without intent this long → "
                             "re-zero (assumption)", lo=0.0, hi=60.0)
    unintended_travel_m: float = key(0.04, "m", "finger travel heard without intent (an open "
                                     "hand at rest) that makes the participant re-zero (a "
                                     "closure is 6 cm; two 60 ms reflex pulses 3.6 cm)",
                                     lo=0.0, hi=1.0)
    quiet_s: float = key(0.1, "s", "the motor's sound must stay off this long to be a stall "
                         "(assumption)", lo=0.0, hi=5.0)
    reopen_s: float = key(0.4, "s", "an open hand heard twitching shut is opened this long "
                          "(a 60 ms pulse closes it 1.8 cm; opening undoes it in 0.1–0.2 s)",
                          lo=0.0, hi=10.0)
    reopen_max_s: float = key(2.0, "s", "a reopening not heard opening goes on at most this "
                              "long", lo=0.0, hi=60.0)
    twitch_again_s: float = key(2.0, "s", "a twitch this soon after the last reopening is the "
                                "hand's own (drift): re-zero", lo=0.0, hi=60.0)
    effort_wait_s: float = key(0.3, "s", "a command the hand does not answer this long makes "
                               "the person squeeze harder (the envelope rises in ~0.3 s)",
                               lo=0.0, hi=10.0)
    effort_rise_s: float = key(0.7, "s", "… rising to a maximal contraction over this long",
                               lo=0.01, hi=10.0)
    max_rezeros: int = key(2, "1", "re-zeros per trial at most", lo=0, hi=100)
    rezero_rest_s: float = key(1.5, "s", "rest at the re-zero position before the re-zero (its "
                               "window is the last 1 s)", lo=1.0, hi=60.0)
    stuck_force_n: float = key(8.0, "N", "a lift resisted by more than this is caught on "
                               "something fixed (a lift of the 100 g cylinder pulls 1–3.5 N; "
                               "bench)", lo=0.0, lo_open=True, hi=1000.0)
    retract_m: float = key(0.08, "m", "the hand is lifted this far clear of the bins after a "
                           "release, before a re-zero and after the clatter (assumption)",
                           lo=0.0, hi=0.5)
    dorsal_shift_m: float = key(0.03, "m", "after a touch outside the hand (the back of the "
                                "fingers; beyond the thumb: a finger tap that met nothing) the "
                                "next attempt is shifted this far to that side (assumption)",
                                lo=0.0, hi=0.2)
    touch_wait_s: float = key(3.0, "s", "a finger tap that meets nothing ends after "
                              "this long (assumption)", lo=0.1, hi=60.0)
    side_wait_s: float = key(0.45, "s", "besides a reaction time, how long a closing waits for "
                             "a vibration's side to be told (the perception's 0.35 s window + "
                             "0.1 s; assumption)", lo=0.0, hi=10.0)
    load_sd_frac: float = key(1.0, "1", "SD of the felt change of the hand's load while "
                              "carrying ÷ the person's push threshold (the threshold at d′ = 1, "
                              "76 % correct in 2AFC; assumption): the lightening's likelihood "
                              "of a drop (the object's weight gone) against a hold", lo=0.0,
                              lo_open=True, hi=10.0)
    short_travel_frac: float = key(0.4, "1", "a stall heard after less than this fraction of "
                                   "travel_hold_m means the hand stopped short (weak or "
                                   "blocked), not a grasp: the person squeezes on, harder "
                                   "(assumption)", lo=0.0, hi=1.0)
    rim_high_m: float = key(0.015, "m", "a lowering stopped this far above the expected depth "
                            "is on the end bin's rim: lift this far and feel around "
                            "(assumption)", lo=0.0, hi=0.2)
    stuck_raise_m: float = key(0.015, "m", "after a lift caught on a bin, grasps are made this "
                               "much higher (bench: the object stands 4.4 cm above the rim)",
                               lo=0.0, hi=0.2)
    # constants of the movements, the senses and the decisions
    vision_error_frac: float = key(0.2, "1", "practice with vision: reach and placement errors are "
                                   "this fraction of those without vision (visually guided "
                                   "movement; assumption)", lo=0.0, hi=1.0)
    release_sd_z_frac: float = key(0.5, "1", "vertical error of the remembered release place, "
                                   "as a fraction of release_sd_m (assumption)", lo=0.0, hi=1.0)
    place_sd_z_frac: float = key(0.3, "1", "vertical error of the remembered end-bin position, "
                                 "as a fraction of place_sd_m (the set-down ends on the touch; "
                                 "assumption)", lo=0.0, hi=1.0)
    search_rings: int = key(7, "1", "rings of the search pattern (one deeper, two sideways "
                            "positions per ring of search_step_m; assumption)", lo=1, hi=100)
    search_side_depth_frac: float = key(0.5, "1", "a sideways search position of ring r is also "
                                        "this fraction of r·search_step_m deeper (assumption)",
                                        lo=0.0, hi=2.0)
    min_move_s: float = key(0.15, "s", "shortest duration of a movement segment (assumption: "
                            "the fastest voluntary arm movements)", lo=0.0, hi=5.0)
    pregrasp_raise_m: float = key(0.01, "m", "the pre-grasp point and a back-off are this much "
                                  "higher than the grasp (clear of the rim; assumption)",
                                  lo=0.0, hi=0.1)
    motor_quiet_m_s: float = key(0.01, "m/s", "closing, the motor sounds quiet when the fingers "
                                 "are slower than this (assumption)", lo=0.0, hi=1.0)
    still_m_s: float = key(0.005, "m/s", "fingers slower than this are heard still (the effort "
                           "monitor's silent command; assumption)", lo=0.0, hi=1.0)
    moved_m: float = key(0.005, "m", "heard finger travel below this is 'the fingers did not "
                         "move' (about 1/10 of a closure on the object; assumption)",
                         lo=0.0, hi=0.1)
    intent_settle_s: float = key(0.5, "s", "this long after the last command, fingers moving "
                                 "are drift, not the command's tail (assumption)", lo=0.0,
                                 hi=10.0)
    close_settle_s: float = key(0.3, "s", "this long after a closing command, the open hand is "
                                "watched for twitches (assumption)", lo=0.0, hi=10.0)
    cue_expect_trust: float = key(0.5, "1", "trust in the tactor above which a vibration is "
                                  "expected at a closure, and waited for (assumption)",
                                  lo=0.0, hi=1.0)
    location_hedge: float = key(0.5, "1", "share of a felt location's offset acted on, going "
                                "shallower, re-grasping a lost object or setting down (the "
                                "estimate is noisy; assumption)", lo=0.0, hi=1.0)
    adjust_min_m: float = key(0.01, "m", "smallest move along the approach after a felt "
                              "location asks for a deeper or shallower grasp (assumption)",
                              lo=0.0, hi=0.1)
    adjust_open_frac: float = key(0.5, "1", "such an adjustment opens the hand for this fraction "
                                  "of open_time_s (assumption)", lo=0.0, hi=1.0)
    adjust_delay_s: float = key(0.2, "s", "such an adjustment moves after the fingers have begun "
                                "to open, this long (assumption)", lo=0.0, hi=2.0)
    location_sd_min_m: float = key(0.002, "m", "floor of the SD of a felt location's lesson "
                                   "(assumption)", lo=0.0, lo_open=True, hi=0.1)
    carry_settle_s: float = key(0.3, "s", "into a carry this long, a silent tactor and a "
                                "lighter hand are evidence of a drop (assumption)", lo=0.0,
                                hi=10.0)
    load_slow_s: float = key(0.5, "s", "time constant of the load one is used to (the drop "
                             "percept's reference; assumption)", lo=0.01, hi=10.0)
    load_fast_s: float = key(0.05, "s", "time constant of the load felt now (assumption)",
                             lo=0.01, hi=10.0)
    lost_x_min: float = key(0.1, "1", "a lost grasp's felt location this far (0..1 along the "
                            "finger) from the good one shifts the re-grasp (assumption)",
                            lo=0.0, hi=1.0)
    drop_raise_m: float = key(0.02, "m", "after a drop the hand rises this far before searching "
                              "(assumption)", lo=0.0, hi=0.2)
    place_margin_m: float = key(0.01, "m", "the carry goes this far above lift_m over the end "
                                "bin, and the lowering aims this far below the believed "
                                "set-down (it ends on the touch; assumption)", lo=0.0, hi=0.1)
    release_raise_m: float = key(0.003, "m", "at a set-down the hand is held this far above "
                                 "where it stopped, so it opens without pressing (assumption)",
                                 lo=0.0, hi=0.05)
    rezero_settle_s: float = key(0.5, "s", "a re-zero is asked for once the rest has lasted "
                                 "rezero_travel_s less this (assumption)", lo=0.0, hi=10.0)
    rezero_open_delay_s: float = key(0.2, "s", "after a re-zero the hand is opened from this "
                                     "long after it (the controller's re-zero tick; "
                                     "assumption)", lo=0.0, hi=5.0)
    # gaze
    look_away_a: float = key(1.5, "1", "per-participant look-away proportion ~ Beta(a, b)",
                             lo=0.01, hi=100.0)
    look_away_b: float = key(6.5, "1", "Beta b of the look-away proportion", lo=0.01, hi=100.0)
    glance_mean_s: float = key(0.6, "s", "mean duration of a glance away (0.3–1 s)",
                               lo=0.01, hi=10.0)
    glance_shape: float = key(4.0, "1", "shape k of the glance duration's gamma distribution "
                              "(mean glance_mean_s)", lo=0.1, hi=100.0)
    # pacing
    policy_period_s: float = key(0.01, "s", "decision period of the policy (sEMG synthesised "
                                 "in blocks of this length)", lo=0.001, hi=0.1)
    rezero_travel_s: float = key(2.5, "s", "time to reach the re-zero position and return",
                                 lo=0.0, hi=60.0)


@dataclass(frozen=True)
class StudyConfig:
    """Keys of the protocol, scoring and metrics (myotact.study)."""

    # --- study keys ---
    # protocol (paper §II-D)
    limit_s: float = key(60.0, "s", "time limit of one trial", lo=0.0, lo_open=True, hi=3600.0)
    trials: int = key(20, "1", "trials per participant", lo=1, hi=1000)
    participants: int = key(16, "1", "participants of the simulated study (balanced groups)",
                            lo=2, hi=10000)
    practice_vision_successes: int = key(2, "1", "practice with vision ends after this many "
                                         "successes", lo=0, hi=100)
    practice_vision_max_s: float = key(600.0, "s", "practice with vision: safety limit of its "
                                       "total duration", lo=0.0, hi=36000.0)
    practice_blind_s: float = key(300.0, "s", "practice without vision (gaze on the wall target)",
                                  lo=0.0, hi=36000.0)
    practice_blind_successes: int = key(2, "1", "practice without vision ends early after this "
                                        "many successes", lo=0, hi=100)
    workers: int = key(0, "1", "worker processes of `myotact study`; 0 = all cores, 1 = the "
                       "command's own process", lo=0, hi=1024)
    compiled_controller: bool = key(True, "-", "the simulated closed loop runs the compiled "
                                    "controller tick (myotact.control.fast, numba; bit-identical "
                                    "to the reference Controller, tested); false = the reference")
    # scoring geometry tolerances (docs/study.md, "Scoring")
    lift_margin_m: float = key(0.005, "m", "1/3: the object's lowest point must be this far above "
                               "the start-bin rim (or, outside the bin, above the table)",
                               lo=0.0, hi=0.1)
    near_radius_m: float = key(0.06, "m", "2/3: horizontal distance of the carried object's "
                               "centre to the end-bin centre below this", lo=0.0, lo_open=True,
                               hi=0.5)
    footprint_tol_m: float = key(0.0, "m", "1: the object's centre may be this far outside the "
                                 "end bin's inner footprint", lo=0.0, hi=0.1)
    floor_tol_m: float = key(0.002, "m", "1: the object's lowest point must be within this of the "
                             "end bin's floor (the plate beside the bin lies 3 mm lower)",
                             lo=0.0, lo_open=True, hi=0.05)
    rest_speed_m_per_s: float = key(0.02, "m/s", "1: the object rests when its speed is below "
                                    "this", lo=0.0, lo_open=True, hi=1.0)
    settle_s: float = key(0.2, "s", "1: placed, resting and released continuously for this long "
                          "before the experimenter's button", lo=0.0, hi=10.0)
    rest_window_s: float = key(0.1, "s", "1: the object's speed for \"resting\" is the "
                               "displacement of its mean position over the last half of this "
                               "window from the first half's (motion-capture noise of 0.5 mm SD "
                               "gives < 5 mm/s; docs/study.md, \"Scoring\")", lo=0.002, hi=2.0)
    success_floor_s: float = key(0.1, "s", "time remaining of a success right at the limit "
                                 "(paper: 0.1 s)", lo=0.0, hi=10.0)
    # metrics (docs/study.md, "Metrics")
    contact_debounce_s: float = key(0.02, "s", "a contact onset counts only after at least this "
                                    "long without contact (sensor chatter is one contact)",
                                    lo=0.0, hi=10.0)
    grasp_hold_s: float = key(1.0, "s", "exploration rate: the grasp is the first run of "
                              "pressure >= p_grasp_v held this long (0 = its first tick)",
                              lo=0.0, hi=60.0)
    grasp_fallback_s: float = key(1.0, "s", "pressure sensor failed: the grasp is the first "
                                  "palmar contact held this long", lo=0.0, lo_open=True, hi=60.0)
    failed_sensors: str = key("", "-", "injected sensor failures, space-separated "
                              "PARTICIPANT:SENSOR with SENSOR pressure, contact or gaze, "
                              "e.g. \"P03:pressure P11:gaze\"; their metrics become missing")
    # XDF import (LabRecorder): stream names
    xdf_emg: str = key("myotact.emg", "-", "XDF import: name of the sEMG stream")
    xdf_pressure: str = key("myotact.pressure", "-", "XDF import: name of the pressure stream")
    xdf_contact: str = key("myotact.contact", "-", "XDF import: name of the contact stream")
    xdf_motor: str = key("myotact.motor", "-", "XDF import: name of the motor-command stream "
                         "(u_close, u_open, motor)")
    xdf_markers: str = key("myotact.markers", "-", "XDF import: name of the marker stream "
                           "(trial start/end)")
    xdf_gaze: str = key("myotact.gaze", "-", "XDF import: name of the gaze stream (1 channel: "
                        "1 = on the wall target's area of interest)")
    xdf_mocap: str = key("myotact.mocap", "-", "XDF import: name of the object motion-capture "
                         "stream (x, y, z in m; optional)")
    xdf_max_gap_s: float = key(0.1, "s", "XDF import: a stream's sample is held at most this "
                               "long; a longer gap in a trial (or a stream starting later or "
                               "ending earlier) makes its sensor failed for that trial",
                               lo=0.001, hi=10.0)


@dataclass(frozen=True)
class RuntimeConfig:
    """Keys of the real-time runtime (myotact.runtime)."""

    # --- runtime keys ---
    spin_s: float = key(0.0001, "s", "the loop sleeps until this long before a tick opens, "
                        "then spins (sleep overshoot margin)", lo=0.0, hi=0.01)
    late_s: float = key(0.001, "s", "a tick whose command leaves later than this after the end "
                        "of its period counts as late", lo=0.0, hi=1.0)
    early_s: float = key(0.0005, "s", "a tick opens this long before its grid time D_k and answers "
                         "as soon as its inputs are there (window [D_k − early_s, D_k + 1 ms))",
                         lo=0.0, hi=0.00095)
    calibration_pause_s: float = key(3.0, "s", "countdown before each calibration recording",
                                     lo=0.0, hi=60.0)
    realtime_priority: bool = key(True, "-", "`myotact run` asks the OS for SCHED_FIFO priority "
                                  "(needs the right; a warning if refused, then normal priority)")
    auto_trial: bool = key(False, "-", "start trial 0 when `myotact run` starts (as if a "
                           "trial_start command came)")
    auto_trial_wait_s: float = key(0.0, "s", "with auto_trial: wait up to this long for a "
                                   "recorder (LabRecorder) to subscribe to the marker stream "
                                   "before the run starts, so that trial 0's markers are "
                                   "recorded; 0 = do not wait", lo=0.0, hi=600.0)
    bench_seed: int = key(0, "-", "seed of the bench and its scripted participant in "
                          "`myotact serve-bench`", lo=0)


# ---------------------------------------------------------------------------------------------
# Conditions (SYSTEM.md §3.7): named configurations, not branches in the code.
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Condition:
    """What a condition switches on. Sensors are read and recorded in every condition."""

    name: str
    feedback: bool
    reflexes: bool


CONDITION_PRESETS: Mapping[str, Condition] = {
    "standard": Condition("standard", feedback=False, reflexes=False),
    "tactile": Condition("tactile", feedback=True, reflexes=True),
    "feedback": Condition("feedback", feedback=True, reflexes=False),
    "reflexes": Condition("reflexes", feedback=False, reflexes=True),
}


_SECTIONS = {
    "emg": EmgConfig, "calibration": CalibrationConfig, "contact": ContactConfig,
    "pressure": PressureConfig, "feedback": FeedbackConfig, "reflex": ReflexConfig,
    "lsl": LslConfig, "bench": BenchConfig, "participants": ParticipantsConfig,
    "study": StudyConfig, "runtime": RuntimeConfig,
}

_SECTION_TITLES = {
    "emg": "sEMG envelope (SYSTEM.md §3.1)",
    "calibration": "written by the calibration procedure (§3.2)",
    "contact": "contact-location strip (§3.4)",
    "pressure": "thumb pressure sensor (§3.4, §3.6)",
    "feedback": "vibrotactile feedback of contact location (§3.5)",
    "reflex": "over-grasp and anti-slip reflexes (§3.6)",
    "lsl": "inputs of `myotact run`; a stream is taken only with its source_id (§8)",
    "bench": "the MuJoCo bench (§4)",
    "participants": "simulated participants (§5)",
    "study": "protocol, scoring and metrics (§6)",
    "runtime": "the real-time runtime (§8)",
}


@dataclass(frozen=True)
class Config:
    """The whole configuration. Immutable; build changed copies with :meth:`replace`."""

    emg: EmgConfig = field(default_factory=EmgConfig)
    calibration: CalibrationConfig = field(default_factory=CalibrationConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    pressure: PressureConfig = field(default_factory=PressureConfig)
    feedback: FeedbackConfig = field(default_factory=FeedbackConfig)
    reflex: ReflexConfig = field(default_factory=ReflexConfig)
    lsl: LslConfig = field(default_factory=LslConfig)
    bench: BenchConfig = field(default_factory=BenchConfig)
    participants: ParticipantsConfig = field(default_factory=ParticipantsConfig)
    study: StudyConfig = field(default_factory=StudyConfig)
    runtime: RuntimeConfig = field(default_factory=RuntimeConfig)

    def __post_init__(self) -> None:
        for name in _SECTIONS:
            _validate_section(name, getattr(self, name))
        _check_relations(self)

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def default(cls) -> "Config":
        return cls()

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "config") -> "Config":
        """Build from a nested mapping (as parsed TOML); unknown sections or keys are errors."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{source}: expected a table of sections, got {type(data).__name__}")
        sections = {}
        for name, table in data.items():
            if name not in _SECTIONS:
                raise ConfigError(f"{source}: unknown section [{name}]; known sections: "
                                  + ", ".join(_SECTIONS))
            if not isinstance(table, Mapping):
                raise ConfigError(f"{source}: [{name}] must be a table")
            sections[name] = _build_section(name, _SECTIONS[name](), table, source)
        try:
            return cls(**sections)
        except ConfigError as exc:          # a rule between keys: say which file broke it
            text = str(exc)
            raise ConfigError(text if text.startswith(source) else f"{source}: {text}") from None

    @classmethod
    def from_toml(cls, text: str, *, source: str = "<string>") -> "Config":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{source}: not valid TOML: {exc}") from None
        return cls.from_dict(data, source=source)

    @classmethod
    def load(cls, path: str | Path) -> "Config":
        """Load a TOML file; keys not in the file keep their defaults."""
        path = Path(path)
        expected = "a TOML config (`myotact config` prints one)"
        with textio.open_text(path, expected, ConfigError) as fh:
            try:
                text = fh.read()
            except UnicodeDecodeError as exc:
                raise ConfigError(textio.decode_error(path, exc, expected)) from None
        return cls.from_toml(text, source=str(path))

    def replace(self, **changes: Mapping[str, Any] | Any) -> "Config":
        """A new Config with some keys changed: ``cfg.replace(reflex={"k_per_v": 2.0})``.

        A value may also be a whole section dataclass.
        """
        new = {}
        for name, change in changes.items():
            if name not in _SECTIONS:
                raise ConfigError(f"unknown section [{name}]")
            if dataclasses.is_dataclass(change):
                new[name] = change
            else:
                new[name] = _build_section(name, getattr(self, name), change, "replace()")
        return dataclasses.replace(self, **new)

    # -- output ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, dict[str, Any]]:
        out: dict[str, dict[str, Any]] = {}
        for name in _SECTIONS:
            sec = getattr(self, name)
            out[name] = {f.name: _plain(getattr(sec, f.name)) for f in fields(sec)}
        return out

    def to_toml(self, *, comments: bool = True) -> str:
        """TOML text of the whole config; with ``comments`` every key carries unit and meaning.

        ``Config.from_toml(cfg.to_toml()) == cfg``.
        """
        lines: list[str] = []
        for name in _SECTIONS:
            sec = getattr(self, name)
            flds = fields(sec)
            if not flds:
                continue
            head = f"[{name}]"
            if comments:
                head = f"{head:<25}# {_SECTION_TITLES[name]}"
            lines.append(head)
            for f in flds:
                assignment = f"{f.name} = {_toml_value(getattr(sec, f.name))}"
                if comments:
                    m = f.metadata
                    rng = _range_text(m)
                    note = f"[{m['unit']}] {m['meaning']}" + (f"; {rng}" if rng else "")
                    assignment = f"{assignment:<24} # {note}" if len(assignment) < 24 else \
                        f"{assignment}  # {note}"
                lines.append(assignment)
            lines.append("")
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------

def _plain(v: Any) -> Any:
    if dataclasses.is_dataclass(v):
        return dataclasses.asdict(v)
    if isinstance(v, tuple):
        return list(v)
    return v


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if dataclasses.is_dataclass(v):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}"
                                for k, x in dataclasses.asdict(v).items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def _range_text(m: Mapping[str, Any]) -> str:
    if m.get("choices"):
        return "one of " + ", ".join(map(str, m["choices"]))
    lo, hi = m.get("lo"), m.get("hi")
    if lo is None and hi is None:
        return ""
    left = "(" if m.get("lo_open") else "["
    right = ")" if m.get("hi_open") else "]"
    return f"range {left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"


def _coerce(section: str, f: dataclasses.Field, value: Any, source: str) -> Any:
    where = f"{source}: [{section}] {f.name}"
    default = getattr(_SECTIONS[section](), f.name)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {_show(value)}: expected true or false")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {_show(value)}: expected an integer")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {_show(value)}: expected a number")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {_show(value)}: expected a string")
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ConfigError(f"{where} = {_show(value)}: expected a list of {len(default)} values")
        kind = type(default[0]) if default else float
        out = []
        for x in value:
            if kind is float:
                if isinstance(x, bool) or not isinstance(x, (int, float)):
                    raise ConfigError(f"{where} = {_show(value)}: expected numbers")
                out.append(float(x))
            else:
                if not isinstance(x, kind):
                    raise ConfigError(f"{where} = {_show(value)}: expected {kind.__name__} values")
                out.append(x)
        return tuple(out)
    if isinstance(default, StreamSpec):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: expected a table {{ name = ..., source_id = ... }}")
        unknown = set(value) - {"name", "source_id"}
        if unknown:
            raise ConfigError(f"{where}: unknown field(s) {sorted(unknown)}; "
                              "expected name and source_id")
        merged = {"name": default.name, "source_id": default.source_id, **value}
        for k, v in merged.items():
            if not isinstance(v, str) or not v:
                raise ConfigError(f"{where}.{k} = {_show(v)}: expected a non-empty string")
        return StreamSpec(**merged)
    raise ConfigError(f"{where}: unsupported key type")  # pragma: no cover


def _build_section(name: str, base: Any, table: Mapping[str, Any], source: str) -> Any:
    known = {f.name: f for f in fields(base)}
    values = {}
    for k, v in table.items():
        if k not in known:
            raise ConfigError(f"{source}: unknown key [{name}] {k}; known keys: "
                              + (", ".join(known) or "(none)"))
        values[k] = _coerce(name, known[k], v, source)
    sec = dataclasses.replace(base, **values)
    _validate_section(name, sec, source)
    return sec


def _check_number(where: str, x: float, m: Mapping[str, Any]) -> None:
    if isinstance(x, float) and not math.isfinite(x):
        raise ConfigError(f"{where} = {_show(x)}: expected a finite number")
    lo, hi = m.get("lo"), m.get("hi")
    bad = (lo is not None and (x < lo or (m.get("lo_open") and x == lo))) or \
          (hi is not None and (x > hi or (m.get("hi_open") and x == hi)))
    if bad:
        raise ConfigError(f"{where} = {_show(x)}: out of range, expected {_range_text(m)[6:]}")


def _validate_section(name: str, sec: Any, source: str = "config") -> None:
    for f in fields(sec):
        v = getattr(sec, f.name)
        m = f.metadata
        where = f"{source}: [{name}] {f.name}"
        if isinstance(v, bool):
            continue
        if isinstance(v, (int, float)):
            _check_number(where, v, m)
        elif isinstance(v, tuple):
            for x in v:
                if isinstance(x, (int, float)) and not isinstance(x, bool):
                    _check_number(where, x, m)
        elif isinstance(v, str) and m.get("choices") and v not in m["choices"]:
            raise ConfigError(f"{where} = {_show(v)}: expected one of {', '.join(m['choices'])}")


def _check_relations(cfg: Config) -> None:
    """Rules that tie several keys together."""
    lo, hi = cfg.emg.bandpass_hz
    if not lo < hi:
        raise ConfigError(f"[emg] bandpass_hz = {list(cfg.emg.bandpass_hz)}: the low edge must be "
                          "below the high edge")
    if not cfg.contact.v_lo < cfg.contact.v_hi:
        raise ConfigError(f"[contact] v_lo = {cfg.contact.v_lo} must be below v_hi = "
                          f"{cfg.contact.v_hi}")
    if not cfg.contact.threshold_v <= cfg.contact.v_lo:
        raise ConfigError(f"[contact] threshold_v = {cfg.contact.threshold_v} must not exceed "
                          f"v_lo = {cfg.contact.v_lo}, or contacts near s = 0 are missed")
    fb = cfg.feedback
    if not fb.grasp_hz <= fb.carrier_hz:
        raise ConfigError(f"[feedback] grasp_hz = {fb.grasp_hz} must not exceed carrier_hz = "
                          f"{fb.carrier_hz} (the carrier falls from carrier_hz to grasp_hz)")
    if fb.render_hz % 1000.0 != 0.0:
        raise ConfigError(f"[feedback] render_hz = {fb.render_hz}: expected a whole multiple of "
                          "the 1000 Hz tick in 1000..192000 Hz (e.g. 8000)")
    _check_lo_hi_pairs(cfg)
    pc = cfg.participants
    if abs(pc.mvc_person_var_frac + pc.mvc_site_var_frac - 1.0) > 1e-9:
        raise ConfigError(f"[participants] mvc_person_var_frac = {pc.mvc_person_var_frac} and "
                          f"mvc_site_var_frac = {pc.mvc_site_var_frac}: the two shares of the "
                          "variance must sum to 1")
    if not pc.close_s_min <= pc.close_s_max:
        raise ConfigError(f"[participants] close_s_min = {pc.close_s_min} must not exceed "
                          f"close_s_max = {pc.close_s_max}")
    c = cfg.calibration
    for ch in ("flexor", "extensor"):
        lo_v, hi_v = getattr(c, f"lower_{ch}"), getattr(c, f"upper_{ch}")
        if not hi_v > lo_v:
            raise ConfigError(f"[calibration] upper_{ch} = {hi_v} must be above lower_{ch} = "
                              f"{lo_v}")


def _check_lo_hi_pairs(cfg: Config) -> None:
    """Every pair of keys named ``…_lo…``/``…_hi…`` in one section: lo ≤ hi (ranges, draws)."""
    for name in _SECTIONS:
        sec = getattr(cfg, name)
        names = {f.name for f in fields(sec)}
        for lo_name in sorted(names):
            parts = lo_name.split("_")
            if "lo" not in parts:
                continue
            hi_name = "_".join("hi" if p == "lo" else p for p in parts)
            if hi_name not in names:
                continue
            lo, hi = getattr(sec, lo_name), getattr(sec, hi_name)
            strict = name == "contact" or lo_name.startswith("adc_")     # ranges, not draws
            if (lo >= hi) if strict else (lo > hi):
                raise ConfigError(f"[{name}] {lo_name} = {lo} must be "
                                  f"{'below' if strict else 'at most'} {hi_name} = {hi}")
