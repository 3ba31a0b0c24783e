"""Causal second-order-section (biquad) cascades, per tick and block-wise, sharing one state.

The coefficients come from :func:`scipy.signal.butter` / :func:`scipy.signal.iirnotch`
(``output='sos'``). Per tick the recursion is hand-rolled on plain Python floats (no numpy call,
no allocation); block-wise it is :func:`scipy.signal.sosfilt` with its ``zi`` state. The two are
the same direct-form-II-transposed recursion in the same operation order, so they give the same
numbers (tested bit for bit against ``sosfilt``) and can be mixed freely: a cascade fed a signal
in chunks, tick by tick or whole gives the same output.
"""
from __future__ import annotations

import numpy as np
import scipy.signal

__all__ = ["SosCascade", "butter_sos", "notch_sos"]


def butter_sos(order: int, cutoff_hz, btype: str, rate_hz: float) -> np.ndarray:
    """Butterworth sections (``scipy.signal.butter(..., output='sos')``)."""
    return scipy.signal.butter(order, cutoff_hz, btype=btype, fs=rate_hz, output="sos")


def notch_sos(notch_hz: float, q: float, rate_hz: float) -> np.ndarray:
    """A second-order IIR notch (``scipy.signal.iirnotch``) as one section."""
    b, a = scipy.signal.iirnotch(notch_hz, q, fs=rate_hz)
    return scipy.signal.tf2sos(b, a)


class SosCascade:
    """A cascade of biquads with its state; ``step`` per sample, ``process`` per block.

    State layout: ``z[2*s]``, ``z[2*s+1]`` are the two delay registers of section ``s``
    (scipy's ``zi[s, 0]``, ``zi[s, 1]``). A cascade with no sections passes its input through.
    """

    __slots__ = ("sos", "_coef", "z", "_step")

    def __init__(self, sos: np.ndarray | None):
        sos = np.zeros((0, 6)) if sos is None else np.atleast_2d(np.asarray(sos, dtype=float))
        if sos.ndim != 2 or sos.shape[1] != 6:
            raise ValueError(f"sos must have shape (n_sections, 6), got {sos.shape}")
        if np.any(sos[:, 3] != 1.0):
            sos = sos / sos[:, 3:4]
        self.sos = sos
        # (b0, b1, b2, a1, a2) per section, as plain floats
        self._coef = tuple((float(r[0]), float(r[1]), float(r[2]), float(r[4]), float(r[5]))
                           for r in sos)
        self.z = [0.0] * (2 * len(self._coef))
        self._step = _make_step(self._coef, self.z)

    @property
    def n_sections(self) -> int:
        return len(self._coef)

    def reset(self) -> None:
        for i in range(len(self.z)):
            self.z[i] = 0.0

    def step(self, x: float) -> float:
        """Filter one sample (plain floats)."""
        return self._step(x)

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter a block (1-D) with :func:`scipy.signal.sosfilt`, carrying the state."""
        x = np.asarray(x, dtype=float)
        if not self._coef:
            return x.copy()
        zi = np.asarray(self.z, dtype=float).reshape(-1, 2)
        y, zf = scipy.signal.sosfilt(self.sos, x, zi=zi)
        self.z[:] = zf.ravel().tolist()
        return y


def _make_step(coef: tuple, z: list):
    """Build the per-sample recursion for these coefficients, unrolled over the sections.

    The generated function is the direct-form-II-transposed recursion of scipy's ``sosfilt``,
    in its operation order:  y = b0*x + z0;  z0 = b1*x - a1*y + z1;  z1 = b2*x - a2*y.
    The coefficients are bound as default arguments (locals: the fastest access in CPython);
    the state lives in the shared list ``z``.
    """
    if not coef:
        return lambda x: x
    args = ["z=z"]
    body = []
    for s, (b0, b1, b2, a1, a2) in enumerate(coef):
        args += [f"b0_{s}={b0!r}", f"b1_{s}={b1!r}", f"b2_{s}={b2!r}",
                 f"a1_{s}={a1!r}", f"a2_{s}={a2!r}"]
        i0, i1 = 2 * s, 2 * s + 1
        body += [
            f"    y = b0_{s} * x + z[{i0}]",
            f"    z[{i0}] = b1_{s} * x - a1_{s} * y + z[{i1}]",
            f"    z[{i1}] = b2_{s} * x - a2_{s} * y",
            "    x = y",
        ]
    src = f"def step(x, {', '.join(args)}):\n" + "\n".join(body) + "\n    return x\n"
    namespace: dict = {"z": z}
    exec(compile(src, "<sos-cascade>", "exec"), namespace)  # noqa: S102 - generated from floats
    return namespace["step"]
