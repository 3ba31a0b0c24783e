"""Fixtures of the runtime tests: unique LSL stream names per test, subprocesses cleaned up.

liblsl is configured (ResolveScope = machine) before anything in this process imports pylsl.
Every test names its streams ``t<random>.<stream>`` with matching source ids, so tests running in
parallel (or other engineers' runs on the same machine) never see each other's streams.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

from myotact.config import Config
from myotact.devices.lsl import configure_liblsl

TREE = Path(__file__).resolve().parents[2]
SRC = TREE / "src"
STREAM_KEYS = ("emg", "pressure", "contact", "motor", "tactor", "markers", "commands")

configure_liblsl(Config.default().lsl)


def unique_streams(tag: str) -> dict:
    return {k: {"name": f"{tag}.{k}", "source_id": f"{tag}-{k}"} for k in STREAM_KEYS}


@pytest.fixture
def tag() -> str:
    return "t" + uuid.uuid4().hex[:10]


@pytest.fixture
def make_config(tmp_path, tag):
    """``make_config(**sections) -> (Config, path)`` with this test's unique stream names."""

    def make(**sections):
        lsl = {**unique_streams(tag), "resolve_timeout_s": 20.0, **sections.pop("lsl", {})}
        cfg = Config.default().replace(lsl=lsl)
        if sections:
            cfg = cfg.replace(**sections)
        path = tmp_path / f"config-{uuid.uuid4().hex[:6]}.toml"
        path.write_text(cfg.to_toml(), encoding="utf-8")
        return cfg, path

    return make


@pytest.fixture
def spawn():
    """``spawn(*args) -> Popen`` of ``python -m ...`` with this tree's src; all ended at teardown."""
    procs: list[subprocess.Popen] = []
    env = {**os.environ, "PYTHONPATH": str(SRC)}

    def start(*args: str, **kw) -> subprocess.Popen:
        p = subprocess.Popen([sys.executable, *args], env=env, cwd=str(TREE),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
        procs.append(p)
        return p

    yield start
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(5)


def finish(p: subprocess.Popen, timeout: float = 60.0) -> tuple[str, str]:
    """Wait for a spawned process; its (stdout, stderr); a non-zero exit fails with stderr."""
    out, err = p.communicate(timeout=timeout)
    if p.returncode != 0:
        raise AssertionError(f"{p.args} exited {p.returncode}:\n{err[-4000:]}")
    return out, err
