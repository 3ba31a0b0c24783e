"""Normalisation (§3.2), the control law (eqs. 1–2) and contact decoding (§9 step 2)."""
import math

import pytest

from myotact.config import Config
from myotact.control import Calibration, ContactDecoder, Controller, Normaliser, ProportionalLaw
from myotact.signals import ContactSide

from conftest import env_config, run_frames


def test_normalisation_hand_worked():
    n = Normaliser(Calibration(-0.1, -0.05, 0.2, 0.5, 0.1, 0.3))
    # S_f = (0.45 - 0.1 - 0.2) / 0.3 = 0.5;  S_x = (0.25 - 0.05 - 0.1) / 0.2 = 0.5
    assert n.step(0.45, 0.25) == pytest.approx((0.5, 0.5))
    assert n.step(0.0, 0.0) == (0.0, 0.0)                  # below lower: clipped to 0
    assert n.step(5.0, 5.0) == (1.0, 1.0)                  # above upper: clipped to 1
    assert n.step(0.6, 0.4) == (1.0, 1.0)                  # exactly upper -> 1


@pytest.mark.parametrize("s_f, s_x, expected", [
    (0.6, 0.2, (0.6, 0.0)),      # eq. 1
    (0.2, 0.6, (0.0, 0.6)),      # eq. 2
    (0.4, 0.4, (0.0, 0.0)),      # neither difference > 0
    (0.0, 0.0, (0.0, 0.0)),
    (1.0, 0.999, (1.0, 0.0)),
])
def test_control_law(s_f, s_x, expected):
    assert ProportionalLaw.step(s_f, s_x) == expected


def test_law_in_the_controller():
    cfg = env_config(calibration={"lower_flexor": 0.1, "upper_flexor": 0.9,
                                  "lower_extensor": 0.1, "upper_extensor": 0.9})
    out = run_frames(Controller(cfg, "standard"), [(0.5, 0.3, 0.0, 0.0), (0.3, 0.7, 0.0, 0.0)])
    assert (out[0].s_flexor, out[0].s_extensor) == pytest.approx((0.5, 0.25))
    assert (out[0].u_close, out[0].u_open, out[0].motor) == pytest.approx((0.5, 0.0, 0.5))
    assert (out[1].u_close, out[1].u_open, out[1].motor) == pytest.approx((0.0, 0.75, -0.75))


# defaults: v_lo 0.5, v_hi 4.5, threshold 0.25, s_tip 0.5
@pytest.mark.parametrize("v, side, x", [
    (0.0, ContactSide.NONE, 0.0),
    (0.2499, ContactSide.NONE, 0.0),
    (0.25, ContactSide.PALMAR, 0.0),     # at threshold: contact; s clipped to 0
    (1.5, ContactSide.PALMAR, 0.5),      # s = 0.25, X = 0.25 / 0.5
    (2.4, ContactSide.PALMAR, 0.95),     # s = 0.475
    (2.5, ContactSide.DORSAL, 1.0),      # s = 0.5 = s_tip: dorsal, X = (1 - 0.5) / 0.5
    (3.5, ContactSide.DORSAL, 0.5),      # s = 0.75
    (4.9, ContactSide.DORSAL, 0.0),      # s clipped to 1
])
def test_contact_decoding(v, side, x):
    got_side, got_x = ContactDecoder(Config.default().contact).step(v)
    assert got_side == side
    assert got_x == pytest.approx(x)


def test_contact_with_other_tip():
    c = Config.default().replace(contact={"s_tip": 0.4, "v_lo": 1.0, "v_hi": 3.0,
                                          "threshold_v": 0.5})
    d = ContactDecoder(c.contact)
    assert d.step(1.4) == (ContactSide.PALMAR, pytest.approx(0.5))   # s = 0.2, X = 0.2/0.4
    assert d.step(2.5) == (ContactSide.DORSAL, pytest.approx(0.25 / 0.6))  # s = 0.75
    assert d.step(0.49) == (ContactSide.NONE, 0.0)
    assert math.isclose(d.step(0.5)[1], 0.0)


def test_motor_adapter_maps_to_the_voltage_range():
    from myotact.control import MotorAdapter
    m = MotorAdapter(1.5, 6.0)
    assert m.volts(0.0) == 0.0
    assert m.volts(1.0) == pytest.approx(6.0) and m.volts(-1.0) == pytest.approx(-6.0)
    assert m.volts(0.5) == pytest.approx(3.75) and m.volts(-0.5) == pytest.approx(-3.75)
    assert m.volts(1e-9) == pytest.approx(1.5)           # any command moves the motor
    assert m.volts(float("nan")) == 0.0 and m.volts(7.0) == pytest.approx(6.0)
    with pytest.raises(ValueError, match="v_min"):
        MotorAdapter(5.0, 2.0)
