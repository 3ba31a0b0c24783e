"""Short videos of a trial: snapshot the bench's state while it runs, render the snapshots after.

    rec = StateRecorder(bench, fps=30)
    ... in the trial loop, after each tick:  rec.tick()
    frames = render_states(bench, rec.states, camera="overview", width=480, height=360)
    write_gif(frames, "trial.gif", fps=30)

Rendering is offscreen (EGL or OSMesa, see :mod:`myotact.bench`) and happens after the trial,
so the closed loop is not slowed by it; a snapshot costs one ``mj_getState`` per frame period.
The bench's state is restored after rendering. GIFs are written with Pillow (a dependency of
matplotlib), so no video encoder is needed.
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np

from myotact.bench.bench import Bench

__all__ = ["StateRecorder", "render_states", "write_gif"]


class StateRecorder:
    """Keeps a full physics snapshot of ``bench`` every 1/``fps`` s of simulated time."""

    def __init__(self, bench: Bench, fps: float = 30.0) -> None:
        if not fps > 0:
            raise ValueError(f"fps = {fps!r}: expected a positive frame rate")
        self.bench = bench
        self.period_s = 1.0 / fps
        self.states: list[np.ndarray] = []
        self._next = bench.time

    def tick(self) -> None:
        """Call after each step; snapshots when a frame is due."""
        if self.bench.data.time >= self._next - 1e-9:
            self.states.append(self.bench.state())
            self._next += self.period_s


def render_states(bench: Bench, states: Iterable[np.ndarray], *, camera: str = "overview",
                  width: int = 480, height: int = 360) -> list[np.ndarray]:
    """RGB frames (height, width, 3) of the snapshots; the bench's own state is restored."""
    keep = bench.state()
    try:
        frames = []
        for s in states:
            bench.set_state(s)
            frames.append(bench.render(camera=camera, width=width, height=height))
        return frames
    finally:
        bench.set_state(keep)


def write_gif(frames: list[np.ndarray], path, fps: float = 30.0) -> Path:
    """An animated GIF of the frames at ``fps`` (looping)."""
    from PIL import Image

    if not frames:
        raise ValueError("write_gif: no frames")
    path = Path(path)
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:],
                   duration=max(1, int(round(1000.0 / fps))), loop=0)
    return path
