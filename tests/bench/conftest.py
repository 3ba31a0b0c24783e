import numpy as np
import pytest

from myotact.bench import Bench
from myotact.bench import bench as bench_module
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


@pytest.fixture(autouse=True)
def every_bench_stays_healthy(monkeypatch):
    """After every test: each Bench it created raised no MuJoCo warning and is finite."""
    created: list = []
    original = bench_module.Bench.__init__

    def tracking_init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        created.append(self)

    monkeypatch.setattr(bench_module.Bench, "__init__", tracking_init)
    yield
    for b in created:
        _assert_healthy(b)
