"""NaN / missing / absurd samples: safe state for the tick, a flag, no crash, no poisoned state."""
import math

import numpy as np
import pytest

from myotact.config import Config
from myotact.control import Controller
from myotact.signals import SensorFrame

from conftest import env_config, run_frames

GOOD = (0.5, 0.1, 1.5, 1.5)     # closing, grasp, palmar contact


@pytest.mark.parametrize("channel", [0, 1, 2, 3])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e9, None])
@pytest.mark.parametrize("condition", ["standard", "tactile"])
def test_bad_sample_gives_safe_tick(channel, bad, condition):
    rows = [GOOD] * 30
    row = list(GOOD)
    row[channel] = bad
    rows[20] = tuple(row)
    out = run_frames(Controller(Config.default(), condition), rows)
    c = out[20]
    assert c.fault == 1
    assert (c.motor, c.u_close, c.u_open, c.tactor_amp, c.tactor_env, c.tactor_hz) == (0,) * 6
    assert all(o.fault == 0 for k, o in enumerate(out) if k != 20)
    for o in out:
        assert all(math.isfinite(getattr(o, f)) for f in ("s_flexor", "u_close", "motor",
                                                         "tactor_amp", "env_flexor"))


def test_nan_time_is_a_fault():
    ctrl = Controller(env_config(), "tactile")
    assert ctrl.step(SensorFrame(math.nan, *GOOD)).fault == 1
    assert ctrl.step(SensorFrame(0.001, *GOOD)).fault == 0


@pytest.mark.parametrize("condition", ["standard", "tactile"])
def test_state_holds_last_good_value(condition, rng):
    """After NaN samples, every later tick equals a run whose NaN samples were replaced by the
    channel's last good value (what the blocks hold), with raw sEMG through the envelope."""
    n = 3000
    x = np.column_stack([rng.normal(0, 0.8, n), rng.normal(0, 0.3, n),
                         1.2 + 0.3 * np.sin(np.arange(n) / 50), np.full(n, 1.5)])
    bad = x.copy()
    holes = rng.choice(np.arange(1, n), 60, replace=False)
    chans = rng.integers(0, 4, 60)
    bad[holes, chans] = np.nan
    held = bad.copy()
    for k in range(1, n):
        m = np.isnan(held[k])
        held[k, m] = held[k - 1, m]
    a = run_frames(Controller(Config.default(), condition), [tuple(r) for r in bad])
    b = run_frames(Controller(Config.default(), condition), [tuple(r) for r in held])
    fault = np.zeros(n, bool)
    fault[holes] = True
    for k in range(n):
        assert a[k].fault == int(fault[k])
        if not fault[k]:
            assert a[k] == b[k]
        assert a[k].fast_slip == b[k].fast_slip and a[k].slow_slip == b[k].slow_slip \
            or fault[k]


def test_fault_count_and_reset():
    ctrl = Controller(env_config(), "tactile")
    run_frames(ctrl, [GOOD, (math.nan,) * 4, GOOD])
    assert ctrl.faults == 1
    ctrl.reset()
    assert ctrl.faults == 0
