"""The bench as a device: the controller cannot tell it from hardware.

    device = BenchDevice(bench, emg_source)
    frame = device.read()          # SensorFrame of this tick: sEMG from the source, sensor volts
    device.write(controller.step(frame))   # applies the motor command and steps the physics 1 ms

``emg_source`` supplies the raw sEMG (V) of each tick, from a simulated participant. It is one of

* a callable ``emg_source(t) -> (flexor_v, extensor_v)``;
* an object with ``emg_block(n) -> ndarray (n, 2)`` (e.g. a
  :class:`myotact.participants.Participant`):
  the device pulls ``block`` ticks at a time and serves them one per tick;
* ``None``: zeros (rest).

Blocks may also be pushed explicitly with :meth:`BenchDevice.push_emg`; pushed samples are served
first. ``last_command`` is the command written in the last tick (the tactor command that a
participant's perception model turns into a percept).
"""
from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from myotact.bench.bench import Bench
from myotact.signals import CommandFrame, SensorFrame

__all__ = ["BenchDevice"]


class BenchDevice:
    """A :class:`~myotact.devices.base.Device` on the simulated bench (1 ms per write)."""

    realtime = False

    def __init__(self, bench: Bench, emg_source=None, *, block: int = 10) -> None:
        if block < 1:
            raise ValueError(f"block = {block!r}: expected a positive number of ticks")
        self.bench = bench
        self.emg_source = emg_source
        self.block = int(block)
        self._queue: deque = deque()
        self.last_command: CommandFrame | None = None
        self._closed = False
        # bound once: the per-tick path does no attribute look-ups beyond these
        self._data = bench.data
        self._model = bench.model
        self._volts = bench.sensor_volts
        self._set_motor = bench.set_motor
        self._mj_step = mujoco.mj_step

    def push_emg(self, samples) -> None:
        """Queue raw sEMG samples, array (n, 2) of flexor, extensor (V), served one per tick."""
        a = np.asarray(samples, dtype=float)
        if a.ndim != 2 or a.shape[1] != 2:
            raise ValueError(f"sEMG block of shape {a.shape}: expected (n, 2) flexor, extensor")
        self._queue.extend(map(tuple, a.tolist()))

    def _emg(self, t: float) -> tuple[float, float]:
        if self._queue:
            return self._queue.popleft()
        src = self.emg_source
        if src is None:
            return 0.0, 0.0
        if hasattr(src, "emg_block"):
            self.push_emg(src.emg_block(self.block))
            return self._queue.popleft()
        f, e = src(t)
        return float(f), float(e)

    def read(self) -> SensorFrame:
        """The frame of this tick: time, the sEMG sample, pressure and contact volts."""
        if self._closed:
            raise RuntimeError("BenchDevice.read() after close()")
        t = self._data.time
        if self._queue:
            f, e = self._queue.popleft()
        else:
            f, e = self._emg(t)
        p, c = self._volts()
        return SensorFrame(t, f, e, p, c)

    def write(self, command: CommandFrame) -> None:
        """Apply the motor command of this tick and advance the physics by one tick (1 ms)."""
        if self._closed:
            raise RuntimeError("BenchDevice.write() after close()")
        self.last_command = command
        self._set_motor(command.motor)
        self._mj_step(self._model, self._data)

    def close(self) -> None:
        """Motor to zero; the bench itself stays usable (it belongs to the caller)."""
        self.bench.set_motor(0.0)
        self._closed = True
