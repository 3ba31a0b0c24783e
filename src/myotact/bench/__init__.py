"""myotact.bench — the MuJoCo bench: hand, fabric sensors, cylinder, bins, force plate.

``from myotact.bench import Bench``; see :mod:`myotact.bench.bench` and docs/bench.md.

Offscreen rendering needs an OpenGL backend without a display: unless ``MUJOCO_GL`` is already
set, this package sets it to ``egl`` (Mesa's EGL, when libEGL is present) or else ``osmesa``,
before MuJoCo is imported. (MuJoCo reads the variable once, at its own import.)
"""
import ctypes.util as _cu
import os as _os

if "MUJOCO_GL" not in _os.environ:
    _os.environ["MUJOCO_GL"] = "egl" if _cu.find_library("EGL") else "osmesa"
    if _os.environ["MUJOCO_GL"] == "osmesa":
        _os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

from myotact.bench.bench import Bench, BenchError, BenchProprioception, TrueContact, Truth  # noqa: E402
from myotact.bench.geometry import Geometry, nominal_geometry  # noqa: E402

__all__ = ["Bench", "BenchError", "BenchProprioception", "TrueContact", "Truth", "Geometry",
           "nominal_geometry"]
