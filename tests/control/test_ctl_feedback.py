"""Vibrotactile command (eq. 3, §9 step 4): amplitude, pulsing envelope, grasp sweep."""
import math

import pytest

from myotact.control import Controller

from conftest import env_config, run_frames

A = 0.5
PALMAR_V = 1.5        # s = 0.25, X = 0.5 with the default strip
DORSAL_V = 3.5        # s = 0.75, X = 0.5
P_LOW = 0.2           # below p_g = 1 V
P_GRASP = 1.5


def test_dorsal_constant_vibration():
    out = run_frames(Controller(env_config(), "tactile"), [(0, 0, P_LOW, DORSAL_V)] * 3)
    for c in out:
        assert c.contact_side == 2 and c.contact_x == pytest.approx(0.5)
        assert c.tactor_amp == pytest.approx(A * math.sqrt(0.5))
        assert (c.tactor_hz, c.tactor_env) == (250.0, 1.0)


def test_palmar_pulsing_envelope_from_onset():
    rows = [(0, 0, P_LOW, 0.0)] * 5 + [(0, 0, P_LOW, PALMAR_V)] * 60
    out = run_frames(Controller(env_config(), "tactile"), rows)
    assert out[4].tactor_amp == 0.0 and out[4].tactor_hz == 0.0
    onset = out[5]
    assert onset.tactor_env == 0.0                           # t_p = 0 in the onset tick
    assert onset.tactor_amp == pytest.approx(A * math.sqrt(0.5))
    assert onset.tactor_hz == 250.0
    # t_p = 10 ms: |sin(2π·4.75·0.010)| = 0.29404...
    assert out[15].tactor_env == pytest.approx(abs(math.sin(2 * math.pi * 4.75 * 0.010)))
    # t_p = 52.63 ms is the envelope's peak (quarter period of 4.75 Hz... at 1/(4·4.75) s)
    assert out[5 + 53].tactor_env == pytest.approx(abs(math.sin(2 * math.pi * 4.75 * 0.053)))


def test_new_palmar_onset_restarts_envelope():
    rows = [(0, 0, P_LOW, PALMAR_V)] * 20 + [(0, 0, P_LOW, DORSAL_V)] + \
           [(0, 0, P_LOW, PALMAR_V)] * 2
    out = run_frames(Controller(env_config(), "tactile"), rows)
    assert out[20].tactor_env == 1.0
    assert out[21].tactor_env == 0.0
    assert out[22].tactor_env == pytest.approx(abs(math.sin(2 * math.pi * 4.75 * 0.001)))


def test_grasp_sweep_250_to_150_in_2_s():
    rows = [(0, 0, P_LOW, PALMAR_V)] * 10 + [(0, 0, P_GRASP, PALMAR_V)] * 2600
    out = run_frames(Controller(env_config(), "tactile"), rows)
    g = 10                                                    # grasp onset tick
    assert out[g - 1].tactor_hz == 250.0
    assert out[g].tactor_hz == pytest.approx(250.0)           # t_g = 0
    assert out[g + 500].tactor_hz == pytest.approx(225.0)     # t_g = 0.5 s
    assert out[g + 1000].tactor_hz == pytest.approx(200.0)
    assert out[g + 1999].tactor_hz == pytest.approx(150.05)
    assert out[g + 2000].tactor_hz == pytest.approx(150.0)
    assert out[g + 2500].tactor_hz == 150.0                   # stays at grasp_hz
    # the palmar envelope keeps its own clock (palmar onset at tick 0)
    assert out[g + 100].tactor_env == pytest.approx(abs(math.sin(2 * math.pi * 4.75 * 0.110)))


def test_sweep_restarts_with_a_new_grasp_and_dorsal_is_not_swept():
    rows = [(0, 0, P_GRASP, PALMAR_V)] * 1000 + [(0, 0, P_LOW, PALMAR_V)] + \
           [(0, 0, P_GRASP, PALMAR_V)] * 2 + [(0, 0, P_GRASP, DORSAL_V)]
    out = run_frames(Controller(env_config(), "tactile"), rows)
    assert out[999].tactor_hz == pytest.approx(250 - 50 * 0.999)
    assert out[1000].tactor_hz == 250.0
    assert out[1001].tactor_hz == pytest.approx(250.0)
    assert out[1002].tactor_hz == pytest.approx(249.95)
    assert out[1003].tactor_hz == 250.0 and out[1003].tactor_env == 1.0


def test_standard_condition_has_no_feedback():
    rows = [(0, 0, P_GRASP, PALMAR_V)] * 5 + [(0, 0, P_LOW, DORSAL_V)] * 5
    for c in run_frames(Controller(env_config(), "standard"), rows):
        assert (c.tactor_amp, c.tactor_hz, c.tactor_env) == (0.0, 0.0, 0.0)
        assert c.contact_side in (1, 2)           # the sensors are still read and reported
