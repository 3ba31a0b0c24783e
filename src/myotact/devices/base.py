"""The device protocol: what the controller talks to, on the bench, on hardware or in replay.

One tick: ``frame = device.read()``; ``command = controller.step(frame)``;
``device.write(command)``. A simulated device also advances its physics by one tick in
``write`` (or an explicit ``step``); a hardware device's time passes by itself. The controller
cannot tell one device from another.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

from myotact.signals import CommandFrame, SensorFrame


@runtime_checkable
class Device(Protocol):
    #: True when time passes by itself (hardware over LSL); False for the bench and replay.
    realtime: bool

    def read(self) -> SensorFrame:
        """The sensor frame of the current tick (NaN for a missing or broken sample)."""
        ...

    def write(self, command: CommandFrame) -> None:
        """Apply the command of the current tick."""
        ...

    def close(self) -> None:
        """Release the device; motor and tactor at zero."""
        ...
