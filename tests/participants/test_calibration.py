"""The real calibration procedure (myotact.control.calibrate) on synthetic sEMG."""
import math

import numpy as np
import pytest

from myotact.config import Config
from myotact.control import Controller
from myotact.participants import draw_cohort
from myotact.signals import SensorFrame
from myotact.study.trial import calibrate_participant


@pytest.fixture(scope="module")
def cohort():
    return draw_cohort(4, seed=11)


def test_thresholds_in_the_papers_relations(cohort):
    cfg = Config.default()
    for p in cohort:
        cal = calibrate_participant(p, cfg)
        e = p.params.emg
        for ch, a_mvc, a_ant, c in (("flexor", e.mvc_rms_flexor_v, e.mvc_rms_extensor_v,
                                     e.crosstalk_fx),
                                    ("extensor", e.mvc_rms_extensor_v, e.mvc_rms_flexor_v,
                                     e.crosstalk_xf)):
            lo, up = getattr(cal, f"lower_{ch}"), getattr(cal, f"upper_{ch}")
            mvc = 2.0 * up                    # upper = 50 % of the MVC mean (paper §II-B-1)
            assert up > lo >= 0.05 * mvc - 1e-12
            # the mean envelope of a Gaussian signal is sqrt(2/π)·RMS
            assert mvc == pytest.approx(math.sqrt(2 / math.pi) * a_mvc, rel=0.1)
            # lower = the channel's reading during the antagonist's MVC: crosstalk + co-contraction
            co = p.params.coactivation
            expect = math.sqrt(2 / math.pi) * math.sqrt(co * a_mvc ** 2 + (c * a_ant) ** 2)
            assert lo == pytest.approx(max(expect, 0.05 * mvc), rel=0.2)
            assert getattr(cal, f"offset_{ch}") < 0      # −(mean envelope at rest)


def test_learned_intent_reaches_the_aimed_command(cohort):
    p = cohort[0]
    cfg = Config.default()
    cal = calibrate_participant(p, cfg)
    ctrl = Controller(cfg.replace(calibration=cal.as_config_section()), "standard")
    for aim in (0.3, 0.7):
        a_f, a_x = p.intent_for_s(aim, 0.0)
        x = p.emg.hold(a_f, a_x, 3.0)
        s = np.array([ctrl.step(SensorFrame(i * 1e-3, f, e, 0.0, 0.0)).s_flexor
                      for i, (f, e) in enumerate(x)])[1000:]
        assert s.mean() == pytest.approx(aim, abs=0.12)
