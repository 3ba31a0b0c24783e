"""Reflexes (eqs. 4–6, §9 steps 5–7): pulses, refractory, arming, disarm, over-grasp.

Pressure low-pass off (``lowpass_hz = 0``) so that dp/dt is the raw backward difference and the
detection ticks can be worked by hand. Defaults: p_g = 1 V, q_fs = −20 V/s, p_ss = −0.3 V over
0.5 s, pulses 60/30 ms, refractory 100 ms, K = 1/V.
"""
import math

import numpy as np
import pytest

from myotact.control import Controller

from conftest import env_config, run_frames

RAW = env_config(pressure={"lowpass_hz": 0.0})
PALMAR_V = 1.5
CLOSE = (0.3, 0.0)          # S_f = 0.3, S_x = 0: u_c = 0.3 with the default calibration
OPEN = (0.0, 0.4)


def rows_of(pressure, emg=CLOSE, contact=PALMAR_V):
    return [(emg[0], emg[1], p, contact) for p in pressure]


def test_fast_slip_pulse_60_ms_from_the_detecting_tick():
    p = [2.0] * 50 + [1.97] + [1.97] * 200        # dp/dt = -30 V/s at tick 50
    out = run_frames(Controller(RAW, "tactile"), rows_of(p))
    fast = [k for k, c in enumerate(out) if c.fast_slip]
    assert fast == [50]
    assert not any(c.slow_slip for c in out[:400])
    assert out[49].u_close == pytest.approx(0.3 * math.exp(-1.0 * 2.0))   # over-grasp
    for k in range(50, 110):                                              # ticks k … k+59
        assert (out[k].u_close, out[k].u_open, out[k].motor) == (1.0, 0.0, 1.0)
    assert out[110].u_close == pytest.approx(0.3 * math.exp(-1.97))


def test_threshold_is_inclusive():
    # (1.98 - 2.0)/0.001 = -20.000000000000018 in floating point; use an exactly representable
    # step: 0.25 V and q_fs = -250 V/s -> dp/dt = -250 exactly: detected (≤)
    cfg = env_config(pressure={"lowpass_hz": 0.0}, reflex={"q_fast_v_per_s": -250.0})
    out = run_frames(Controller(cfg, "tactile"), rows_of([2.0] * 5 + [1.75] * 5))
    assert [k for k, c in enumerate(out) if c.fast_slip] == [5]
    out = run_frames(Controller(cfg, "tactile"), rows_of([2.0] * 5 + [1.7505] * 5))
    assert not any(c.fast_slip for c in out)


def test_slow_slip_pulse_30_ms():
    # a ramp of -1 mV per tick (-1 V/s, not fast): p[k] - p[k-500] = -0.5 V < -0.3 once 301+ ticks
    # of ramp lie in the window; the ramp starts at tick 600 (after k ≥ W = 500)
    p = np.concatenate([np.full(600, 3.0), 3.0 - 0.001 * np.arange(1, 501)])
    out = run_frames(Controller(RAW, "tactile"), rows_of(p))
    # first k with p[k] - p[k-500] < -0.3: p[k] = 3 - 0.001 (k - 599) and p[k-500] = 3
    # -> 0.001 (k - 599) > 0.3 -> k - 599 ≥ 301 (0.301 > 0.3) -> k = 900 (floating point aside)
    slow = [k for k, c in enumerate(out) if c.slow_slip]
    d = p[500:] - p[:-500]
    k0 = 500 + int(np.flatnonzero(d < -0.3)[0])
    assert slow[0] == k0 and abs(k0 - 900) <= 1
    assert slow == [k0, k0 + 100]                      # refractory 100 ms, then again
    for k in range(k0, k0 + 30):
        assert out[k].u_close == 1.0
    assert out[k0 + 30].u_close < 1.0


def test_refractory_spacing():
    p = 4.0 - 0.05 * np.arange(60)                     # -50 V/s every tick
    out = run_frames(Controller(RAW, "tactile"), rows_of(np.concatenate([[4.0] * 3, p, p, p])))
    fast = [k for k, c in enumerate(out) if c.fast_slip]
    assert fast and np.all(np.diff(fast) == 100)


def test_refractory_zero_restarts_the_pulse():
    cfg = env_config(pressure={"lowpass_hz": 0.0}, reflex={"refractory_s": 0.0})
    p = [2.0] * 5 + [1.9, 1.8, 1.7] + [1.7] * 100
    out = run_frames(Controller(cfg, "tactile"), rows_of(p))
    assert [k for k, c in enumerate(out) if c.fast_slip] == [5, 6, 7]
    assert out[7 + 59].u_close == 1.0 and out[7 + 60].u_close < 1.0


def test_not_armed_without_grasp():
    p = [0.9] * 50 + [0.5] * 50                         # never reaches p_g = 1 V
    out = run_frames(Controller(RAW, "tactile"), rows_of(p))
    assert not any(c.fast_slip or c.slow_slip for c in out)


def test_armed_stays_after_the_grasp_until_opening():
    p = [1.2] * 20 + [0.8] * 20 + [0.5] * 20           # drops below p_g: still armed
    out = run_frames(Controller(RAW, "tactile"), rows_of(p))
    assert [k for k, c in enumerate(out) if c.fast_slip] == [20]


def test_voluntary_opening_disarms_and_cancels_the_pulse():
    p = [2.0] * 10 + [1.9] * 100
    rows = rows_of(p)
    rows[20] = (OPEN[0], OPEN[1], 1.9, PALMAR_V)        # the user opens in the pulse
    out = run_frames(Controller(RAW, "tactile"), rows)
    assert out[10].fast_slip == 1 and out[19].u_close == 1.0
    assert (out[20].u_close, out[20].u_open) == (0.0, pytest.approx(0.4))
    assert out[21].u_close == pytest.approx(0.3 * math.exp(-1.9))   # pulse gone
    # disarmed: a drop right after the opening is a release, not a slip ...
    rows2 = rows_of([2.0] * 10) + [(OPEN[0], OPEN[1], v, PALMAR_V) for v in (2.0, 1.5, 1.0, 0.5)]
    out2 = run_frames(Controller(RAW, "tactile"), rows2)
    assert not any(c.fast_slip or c.slow_slip for c in out2)
    # ... until a new grasp (p ≥ p_g without opening) re-arms
    rows3 = rows2 + [(0.3, 0.0, 1.2, PALMAR_V), (0.3, 0.0, 1.0, PALMAR_V)]
    out3 = run_frames(Controller(RAW, "tactile"), rows3)
    assert [k for k, c in enumerate(out3) if c.fast_slip] == [len(rows2) + 1]


def test_no_detection_in_the_first_tick_and_fast_before_slow():
    out = run_frames(Controller(RAW, "tactile"), rows_of([5.0]))
    assert out[0].fast_slip == 0
    # a tick that is both fast and slow counts as fast
    p = [3.0] * 600 + [2.0]
    out = run_frames(Controller(RAW, "tactile"), rows_of(p))
    assert (out[600].fast_slip, out[600].slow_slip) == (1, 0)


def test_standard_flags_slips_without_reflex():
    p = [2.0] * 50 + [1.9] * 10
    out = run_frames(Controller(RAW, "standard"), rows_of(p))
    assert out[50].fast_slip == 1
    assert all(c.u_close == pytest.approx(0.3) for c in out)     # no pulse, no over-grasp


def test_over_grasp_only_with_palmar_contact_during_grasp():
    out = [run_frames(Controller(RAW, "tactile"), [row])[0]
           for row in [(0.8, 0.0, 2.0, PALMAR_V), (0.8, 0.0, 2.0, 3.5),
                       (0.8, 0.0, 0.99, PALMAR_V), (0.8, 0.0, 2.0, 0.0)]]
    assert out[0].u_close == pytest.approx(0.8 * math.exp(-2.0))   # 0.10827
    assert out[0].motor == pytest.approx(0.108268, abs=1e-6)
    assert out[1].u_close == pytest.approx(0.8)                    # dorsal
    assert out[2].u_close == pytest.approx(0.8)                    # p < p_g
    assert out[3].u_close == pytest.approx(0.8)                    # no contact
    k = env_config(pressure={"lowpass_hz": 0.0}, reflex={"k_per_v": 2.5})
    assert run_frames(Controller(k, "tactile"), [(0.8, 0, 2.0, PALMAR_V)])[0].u_close == \
        pytest.approx(0.8 * math.exp(-5.0))


def test_detection_uses_the_low_passed_pressure():
    """With the 30 Hz low-pass a one-tick -30 mV step is spread out: dp_f/dt stays > -20 V/s."""
    p = [2.0] * 200 + [1.97] * 100
    lp = run_frames(Controller(env_config(), "tactile"), rows_of(p))
    raw = run_frames(Controller(RAW, "tactile"), rows_of(p))
    assert not any(c.fast_slip for c in lp)
    assert sum(c.fast_slip for c in raw) == 1
