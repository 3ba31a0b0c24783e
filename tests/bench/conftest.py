import numpy as np
import pytest

from myotact.bench import Bench
from myotact.config import Config


@pytest.fixture
def bench():
    b = Bench(Config.default(), seed=3)
    yield b
    b.close()


def _assert_healthy(b: Bench) -> None:
    """No MuJoCo warning and a finite state (every physics test ends with this)."""
    assert b.warnings() == {}, b.warnings()
    assert np.all(np.isfinite(b.data.qpos)) and np.all(np.isfinite(b.data.qvel))


@pytest.fixture
def assert_healthy():
    return _assert_healthy
