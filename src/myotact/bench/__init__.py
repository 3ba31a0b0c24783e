"""myotact.bench — the MuJoCo bench: hand, fabric sensors, cylinder, bins, force plate.

``from myotact.bench import Bench``; see :mod:`myotact.bench.bench` and docs/bench.md.

Offscreen rendering needs an OpenGL backend without a display: unless ``MUJOCO_GL`` is already
set, this package sets it to ``egl`` (Mesa's EGL, when libEGL is present) or else ``osmesa``
(when libOSMesa is), before MuJoCo is imported. MuJoCo reads the variable once, at its own
import, so the choice cannot change later in the process; set ``MUJOCO_GL`` yourself to force
one.
"""
import ctypes.util as _cu
import os as _os

if "MUJOCO_GL" not in _os.environ:
    if _cu.find_library("EGL"):
        _os.environ["MUJOCO_GL"] = "egl"
    elif _cu.find_library("OSMesa"):
        _os.environ["MUJOCO_GL"] = "osmesa"
        _os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

from myotact.bench.bench import (Bench, BenchError, BenchProprioception,  # noqa: E402
                                  TrueContact, Truth)
from myotact.bench.geometry import Geometry, nominal_geometry  # noqa: E402

__all__ = ["Bench", "BenchError", "BenchProprioception", "TrueContact", "Truth", "Geometry",
           "nominal_geometry"]
