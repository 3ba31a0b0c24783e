"""Property tests (hypothesis): for any finite inputs the outputs are finite and in range."""
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from myotact.config import Config
from myotact.control import Controller, TactorSynth
from myotact.signals import SensorFrame

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
volts = st.one_of(st.floats(-1.0, 6.0), finite)
frame = st.tuples(volts, volts, volts, volts)

CFGS = [Config.default(), Config.default().replace(emg={"envelope": False}),
        Config.default().replace(emg={"envelope": False}, pressure={"lowpass_hz": 0.0},
                                 reflex={"refractory_s": 0.0, "k_per_v": 100.0})]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(rows=st.lists(frame, min_size=1, max_size=120), which=st.integers(0, 2),
       condition=st.sampled_from(["standard", "tactile"]))
def test_outputs_finite_and_in_range(rows, which, condition):
    cfg = CFGS[which]
    ctrl = Controller(cfg, condition)
    fb = cfg.feedback
    for k, r in enumerate(rows):
        c = ctrl.step(SensorFrame(k * 0.001, *r))
        vals = (c.s_flexor, c.s_extensor, c.u_close, c.u_open, c.motor, c.contact_x,
                c.tactor_amp, c.tactor_hz, c.tactor_env)
        assert all(math.isfinite(v) for v in vals)
        assert 0.0 <= c.s_flexor <= 1.0 and 0.0 <= c.s_extensor <= 1.0
        assert 0.0 <= c.u_close <= 1.0 and 0.0 <= c.u_open <= 1.0
        assert -1.0 <= c.motor <= 1.0 and c.motor == c.u_close - c.u_open
        assert c.u_close == 0.0 or c.u_open == 0.0
        assert 0.0 <= c.contact_x <= 1.0 and c.contact_side in (0, 1, 2)
        assert 0.0 <= c.tactor_amp <= fb.amplitude_a and 0.0 <= c.tactor_env <= 1.0
        assert c.tactor_hz == 0.0 or fb.grasp_hz <= c.tactor_hz <= fb.carrier_hz
        assert c.fast_slip in (0, 1) and c.slow_slip in (0, 1) and c.fast_slip + c.slow_slip <= 1


cmd = st.tuples(st.floats(0, 2.0), st.floats(0, 1000.0), st.floats(0, 1.0))


@settings(max_examples=60, deadline=None)
@given(cmds=st.lists(cmd, min_size=1, max_size=300),
       rms=st.floats(0.01, 0.5), window=st.floats(0.001, 0.05))
def test_tactor_current_within_limits(cmds, rms, window):
    cfg = Config.default().replace(feedback={"rms_limit_a": rms, "rms_window_s": window})
    syn = TactorSynth(cfg)
    a = np.array(cmds)
    i = syn.render(a[:, 0], a[:, 1], a[:, 2])
    assert np.all(np.isfinite(i))
    assert np.max(np.abs(i)) <= cfg.feedback.peak_limit_a
    n = syn.window_n
    c = np.concatenate([[0.0], np.cumsum(i * i)])
    windows = c[n:] - c[:-n] if i.size >= n else c[-1:]
    assert np.max(windows) <= rms * rms * n * (1 + 1e-9) + 1e-12
