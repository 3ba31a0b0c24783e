"""Helpers for the controller tests: configs with hand-workable settings and frame runners."""
import numpy as np
import pytest

from myotact.config import Config
from myotact.control import Controller
from myotact.signals import SensorFrame


def env_config(**sections) -> Config:
    """Default config with envelope inputs (emg.envelope = false), plus overrides."""
    emg = {"envelope": False, **sections.pop("emg", {})}
    return Config.default().replace(emg=emg, **sections)


def run_frames(ctrl: Controller, rows, t0: float = 0.0):
    """rows: iterable of (emg_f, emg_x, pressure, contact_raw); one tick each."""
    out = []
    for k, (a, b, p, v) in enumerate(rows):
        out.append(ctrl.step(SensorFrame(t0 + k * 0.001, a, b, p, v)))
    return out


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
