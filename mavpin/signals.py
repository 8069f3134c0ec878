"""Inputs as functions of time: constants, callables ``t → array`` and sampled signals.

:func:`as_signal` turns what a user passes to :func:`mavpin.simulate` into a :class:`Signal`
``s(t) -> (n,)``:

* ``None`` → zeros (n,);
* a constant array (n,) → that value at every time;
* a callable ``f(t) -> (n,)`` → called at every stage time of the integrator;
* samples ``values`` (N, n) on a strictly increasing time grid ``times`` (N,) [s] →
  piecewise-linear interpolation (``interpolation="linear"``, default) or zero-order hold
  (``"hold"``: the value of the last sample at or before ``t``). Before the first and after the
  last sample the end values are held.

Every value is checked: shape ``(n,)`` and finite; an error names the input, the shape or value
it got and what is expected. A zero-order-hold signal is discontinuous at its samples: a fixed
step integrator keeps its order only when its steps hit the sample times (the last stage of a
step is evaluated just below its end, :mod:`mavpin.integrate`); the adaptive scheme finds jumps
inside its steps by itself, at the cost of rejected steps.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True, slots=True)
class Signal:
    """A vector input ``s(t)`` of length ``n`` called ``name`` (see module docstring)."""

    name: str
    n: int
    constant: np.ndarray | None = None
    function: Callable[[float], object] | None = None
    times: np.ndarray | None = None
    values: np.ndarray | None = None
    hold: bool = False

    def __call__(self, t: float) -> np.ndarray:
        if self.constant is not None:
            return self.constant
        if self.function is not None:
            return _check(self.name, self.n, self.function(t), f"{self.name}({t!r})")
        times, values = self.times, self.values
        if self.hold:
            k = int(np.searchsorted(times, t, side="right")) - 1
            return values[min(max(k, 0), len(times) - 1)]
        if t <= times[0]:
            return values[0]
        if t >= times[-1]:
            return values[-1]
        k = int(np.searchsorted(times, t, side="right")) - 1
        s = (t - times[k]) / (times[k + 1] - times[k])
        return (1.0 - s) * values[k] + s * values[k + 1]


def _check(name: str, n: int, x, what: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} is {x!r}; expected {n} numbers") from None
    if arr.shape != (n,):
        arr = arr.ravel() if arr.size == n else arr
        if arr.shape != (n,):
            raise ValueError(f"{what} has shape {np.shape(x)}; expected ({n},)")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} holds non-finite values {arr}")
    return arr


def as_signal(x, n: int, name: str, times=None, interpolation: str = "linear") -> Signal:
    """A :class:`Signal` of length ``n`` from ``x`` (see module docstring)."""
    if interpolation not in ("linear", "hold"):
        raise ValueError(f"interpolation={interpolation!r}: use 'linear' (piecewise linear) or "
                         "'hold' (zero-order hold)")
    if isinstance(x, Signal):
        if x.n != n:
            raise ValueError(f"{name}: signal has {x.n} entries; expected {n}")
        return x
    if x is None:
        c = np.zeros(n)
        c.setflags(write=False)
        return Signal(name, n, constant=c)
    if callable(x):
        return Signal(name, n, function=x)
    arr = np.asarray(x, dtype=float)
    if times is None:
        c = _check(name, n, arr, name).copy()
        c.setflags(write=False)
        return Signal(name, n, constant=c)
    t = np.asarray(times, dtype=float).ravel()
    if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"{name}: the time grid must be a finite, strictly increasing 1-D array "
                         f"[s], got {times!r}")
    if arr.ndim == 1 and n == 1 and arr.size == t.size:
        arr = arr.reshape(-1, 1)
    if arr.shape != (t.size, n):
        raise ValueError(f"{name}: samples have shape {arr.shape}; with {t.size} sample times and "
                         f"{n} entries they must be ({t.size}, {n})")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: samples hold non-finite values")
    arr = arr.copy()
    arr.setflags(write=False)
    t.setflags(write=False)
    return Signal(name, n, times=t, values=arr, hold=interpolation == "hold")


__all__ = ["Signal", "as_signal"]
