"""Causal second-order-section (biquad) cascades, per tick and block-wise, sharing one state.

The coefficients come from :func:`scipy.signal.butter` / :func:`scipy.signal.iirnotch`
(``output='sos'``). Per tick the recursion is hand-rolled on plain Python floats (no numpy call,
no allocation beyond the result); block-wise it is :func:`scipy.signal.sosfilt` with its ``zi``
state. The two are the same direct-form-II-transposed recursion in the same operation order, so
they give the same numbers (tested bit for bit against ``sosfilt``) and can be mixed freely: a
cascade fed a signal in chunks, tick by tick or whole gives the same output.

A :class:`SosChain` is several cascades with an optional full-wave rectifier between them (the
sEMG envelope is band-pass → |·| → low-pass); its per-tick function is generated once, unrolled
over all sections, with the coefficients as literals and the delay registers as closure cells
(the fastest storage CPython offers a function). Note: a filter fed exact zeros for seconds
decays into subnormal floats, which x86 computes about 2× slower; real and simulated sEMG and
pressure carry noise or a constant and never get there.
"""
from __future__ import annotations

import numpy as np
import scipy.signal

__all__ = ["SosChain", "SosCascade", "butter_sos", "notch_sos"]


def butter_sos(order: int, cutoff_hz, btype: str, rate_hz: float) -> np.ndarray:
    """Butterworth sections (``scipy.signal.butter(..., output='sos')``)."""
    return scipy.signal.butter(order, cutoff_hz, btype=btype, fs=rate_hz, output="sos")


def notch_sos(notch_hz: float, q: float, rate_hz: float) -> np.ndarray:
    """A second-order IIR notch (``scipy.signal.iirnotch``) as one section."""
    b, a = scipy.signal.iirnotch(notch_hz, q, fs=rate_hz)
    return scipy.signal.tf2sos(b, a)


def _normalise(sos) -> np.ndarray:
    sos = np.zeros((0, 6)) if sos is None else np.atleast_2d(np.asarray(sos, dtype=float))
    if sos.ndim != 2 or sos.shape[1] != 6:
        raise ValueError(f"sos must have shape (n_sections, 6), got {sos.shape}")
    if sos.size and np.any(sos[:, 3] != 1.0):
        sos = sos / sos[:, 3:4]
    return sos


class SosChain:
    """Cascades ``stages[0]``, ``|·|``, ``stages[1]``, ``|·|``, ... (``rectify`` between stages).

    ``step(x)`` filters one sample; ``process(block)`` a 1-D block with ``sosfilt``; both carry
    the same state. With ``rectify=False`` the stages simply follow each other.
    """

    __slots__ = ("stages", "rectify", "step", "_get", "_put", "_n")

    def __init__(self, stages, rectify: bool = False):
        self.stages = tuple(_normalise(s) for s in stages)
        self.rectify = bool(rectify)
        self._n = sum(len(s) for s in self.stages)
        self.step, self._get, self._put = _generate(self.stages, self.rectify)

    @property
    def n_sections(self) -> int:
        return self._n

    @property
    def state(self) -> list[float]:
        """Delay registers, section by section (scipy's ``zi[s, 0], zi[s, 1]``)."""
        return self._get()

    @state.setter
    def state(self, z) -> None:
        z = [float(v) for v in z]
        if len(z) != 2 * self._n:
            raise ValueError(f"state needs {2 * self._n} values, got {len(z)}")
        self._put(z)

    def reset(self) -> None:
        self._put([0.0] * (2 * self._n))

    def __reduce__(self):
        # the generated functions cannot be pickled: rebuild them, with the state
        return (_restore, (type(self), self.stages, self.rectify, self._get()))

    def process(self, x) -> np.ndarray:
        """Filter a 1-D block with :func:`scipy.signal.sosfilt`, carrying the state."""
        y = np.array(x, dtype=float)
        if y.size == 0:
            return y
        z = self._get()
        out_z: list[float] = []
        i = 0
        for j, sos in enumerate(self.stages):
            if j and self.rectify:
                np.abs(y, out=y)
            m = len(sos)
            if m:
                zi = np.asarray(z[2 * i:2 * (i + m)], dtype=float).reshape(m, 2)
                y, zf = scipy.signal.sosfilt(sos, y, zi=zi)
                out_z.extend(zf.ravel().tolist())
            i += m
        self._put(out_z)
        return y


class SosCascade(SosChain):
    """One cascade of biquads (a :class:`SosChain` of one stage); ``None`` passes through."""

    __slots__ = ()

    def __init__(self, sos):
        super().__init__([sos])

    @property
    def sos(self) -> np.ndarray:
        return self.stages[0]


def _restore(cls, stages, rectify, state):
    obj = SosChain.__new__(cls)
    SosChain.__init__(obj, stages, rectify)
    obj._put(list(state))
    return obj


def _generate(stages, rectify: bool):
    """Generate ``step(x)``, ``get()``, ``put(z)`` for these stages, unrolled.

    The recursion is scipy's ``sosfilt`` (direct form II transposed), in its operation order:
    ``y = b0*x + z0;  z0 = b1*x - a1*y + z1;  z1 = b2*x - a2*y``.
    """
    n = sum(len(s) for s in stages)
    names = [f"z{i}" for i in range(2 * n)]
    body: list[str] = []
    s = 0
    for j, sos in enumerate(stages):
        if j and rectify:
            body.append("        if x < 0.0:\n            x = -x")
        for row in sos:
            b0, b1, b2, _, a1, a2 = (float(v) for v in row)
            z0, z1 = names[2 * s], names[2 * s + 1]
            body += [f"        y = {b0!r} * x + {z0}",
                     f"        {z0} = {b1!r} * x - {a1!r} * y + {z1}",
                     f"        {z1} = {b2!r} * x - {a2!r} * y",
                     "        x = y"]
            s += 1
    if not names:                       # no sections: identity (or |x| between nothing)
        src = "def outer():\n    def step(x):\n        return x\n" \
              "    def get():\n        return []\n    def put(z):\n        pass\n" \
              "    return step, get, put\n"
    else:
        cells = ", ".join(names)
        src = (
            "def outer():\n"
            f"    {cells} = {', '.join(['0.0'] * len(names))}\n"
            "    def step(x):\n"
            f"        nonlocal {cells}\n"
            + "\n".join(body) + "\n"
            "        return x\n"
            "    def get():\n"
            f"        return [{cells}]\n"
            "    def put(z):\n"
            f"        nonlocal {cells}\n"
            f"        {cells}, = z\n"
            "    return step, get, put\n")
    namespace: dict = {}
    exec(compile(src, "<sos-chain>", "exec"), namespace)  # noqa: S102 - generated from floats
    return namespace["outer"]()
