"""Devices: bench, LSL hardware, replay (see base.Device)."""
from myotact.devices.base import Device

__all__ = ["Device"]
