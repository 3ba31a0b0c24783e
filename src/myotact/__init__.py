"""myotact: sensorimotor-inspired myoelectric prosthesis research software.

The public API is small: the immutable :class:`~myotact.config.Config`, the signal frames of
:mod:`myotact.signals`, and the packages of each layer (control, bench, devices, participants,
study, stats, report, runtime). See ``docs/`` and the README.
"""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("myotact")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0"

__all__ = ["__version__"]
