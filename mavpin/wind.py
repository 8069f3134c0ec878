"""Wind: the velocity of the air in the world frame ``{s}``.

A wind is either a **constant** vector ``w_s`` [m/s] in ``{s}`` or a **user function**
``f(p_s, t) -> w_s`` of the world position ``p_s`` (3,) [m] and time ``t`` [s] returning the
air velocity (3,) [m/s] in ``{s}`` at that point. Aerodynamic wrenches (thesis §3.2.1) and body
drag (eq. 3.1.7) use the airspeed ``v − w``, the velocity of a frame relative to the air.

The same object serves the numpy path (Pinocchio) and the CasADi path (closed form, optimal
control): a constant wind is lifted to the backend of the query; a user function is called with
whatever the caller has — numpy (3,) arrays, or CasADi (3, 1) columns when the position is
symbolic — so a function meant for optimal control must be written with operations CasADi
understands (``mavpin.backend.ops(p)`` gives a namespace that works for both). Its result is
checked: 3 entries, finite for numbers; anything else raises :class:`ValueError` naming the
function, the returned shape and what is expected.

``as_wind(x)`` accepts ``None`` (no wind), a 3-vector, a callable or a :class:`Wind`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import casadi as ca
import numpy as np

from .backend import NUMPY, is_symbolic, ops

WindFunction = Callable[[Any, Any], Any]
"""``f(p_s, t) -> w_s``: world position (3,) [m], time [s] → air velocity (3,) [m/s] in ``{s}``."""


@dataclass(frozen=True, slots=True)
class Wind:
    """A constant wind (``velocity``) or a wind field (``function``); exactly one is set.

    velocity : (3,) read-only air velocity in ``{s}`` [m/s], or ``None``.
    function : ``f(p_s, t) -> (3,)`` in ``{s}`` [m/s], or ``None``.
    """

    velocity: np.ndarray | None = None
    function: WindFunction | None = None

    # -- construction ------------------------------------------------------------------
    @classmethod
    def calm(cls) -> "Wind":
        """No wind (``w_s = 0``)."""
        return cls.constant((0.0, 0.0, 0.0))

    @classmethod
    def constant(cls, velocity) -> "Wind":
        """A uniform, steady wind ``velocity`` (3,) [m/s] in ``{s}``."""
        w = np.array(velocity, dtype=float)
        if w.shape not in ((3,), (3, 1), (1, 3)):
            raise ValueError(f"wind: a constant wind must be a 3-vector [m/s] in the world frame, "
                             f"got shape {w.shape}: {velocity!r}")
        w = w.ravel()
        if not np.all(np.isfinite(w)):
            raise ValueError(f"wind: the constant wind must be finite, got {w}")
        w.setflags(write=False)
        return cls(velocity=w)

    @classmethod
    def from_function(cls, function: WindFunction) -> "Wind":
        """A wind field ``function(p_s, t) -> w_s`` (see the module docstring)."""
        if not callable(function):
            raise ValueError(f"wind: expected a callable f(p_world, t) -> (3,), got {function!r}")
        return cls(function=function)

    @property
    def is_constant(self) -> bool:
        return self.function is None

    # -- evaluation --------------------------------------------------------------------
    def at(self, p_s=None, t=0.0):
        """Air velocity ``w_s`` [m/s] in ``{s}`` at world position ``p_s`` [m] and time ``t`` [s].

        Returns a numpy (3,) array, or a CasADi column if ``p_s`` or ``t`` is symbolic (or
        the user function returns one). ``p_s`` may be ``None`` for a constant wind only.
        """
        if self.function is None:
            w = np.zeros(3) if self.velocity is None else self.velocity
            o = ops(p_s, t)
            return w.copy() if o is NUMPY else ca.DM(w)
        if p_s is None:
            raise ValueError(f"wind: the wind field {_name(self.function)} depends on position, "
                             "but no world position of the frame was given (pass p_s)")
        if not is_symbolic(p_s):
            p_s = np.asarray(p_s, dtype=float).ravel()
        return _checked(self.function, self.function(p_s, t), symbolic=is_symbolic(p_s) or is_symbolic(t))


def _name(f) -> str:
    return getattr(f, "__qualname__", None) or repr(f)


def _checked(f, w, symbolic: bool):
    """The user function's result ``w`` as a (3,) numpy array or (3, 1) CasADi column."""
    if symbolic and not is_symbolic(w) and isinstance(w, (list, tuple, np.ndarray)):
        items = list(np.asarray(w, dtype=object).ravel())
        if any(is_symbolic(e) for e in items):  # e.g. np.array([p[2], 0, 0]) of CasADi entries
            w = ca.vertcat(*items) if len(items) == np.size(w) else w
    if is_symbolic(w):
        if w.shape not in ((3, 1), (1, 3)):
            raise ValueError(f"wind: {_name(f)}(p_world, t) returned a CasADi value of shape "
                             f"{w.shape}; it must return the air velocity as a 3-vector [m/s] in "
                             "the world frame")
        w = ca.vec(w)
        if isinstance(w, ca.DM) and not np.all(np.isfinite(w.full())):
            raise ValueError(f"wind: {_name(f)}(p_world, t) returned non-finite values {w.full().ravel()}")
        return w
    try:
        arr = np.asarray(w, dtype=float)
    except (TypeError, ValueError):
        hint = (" — called with CasADi symbols, it must build its result with CasADi-aware "
                "operations, e.g. o = mavpin.backend.ops(p); o.vec(...)") if symbolic else ""
        raise ValueError(f"wind: {_name(f)}(p_world, t) returned {w!r}; it must return the air "
                         f"velocity as a 3-vector [m/s] in the world frame{hint}") from None
    if arr.shape not in ((3,), (3, 1), (1, 3)):
        raise ValueError(f"wind: {_name(f)}(p_world, t) returned an array of shape {arr.shape}; "
                         "it must return the air velocity as a 3-vector [m/s] in the world frame, "
                         "shape (3,)")
    arr = arr.ravel()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"wind: {_name(f)}(p_world, t) returned non-finite values {arr}")
    return ca.DM(arr) if symbolic else arr


def as_wind(wind) -> Wind:
    """``None`` → calm; a :class:`Wind` → itself; a callable → field; else a constant 3-vector."""
    if wind is None:
        return Wind.calm()
    if isinstance(wind, Wind):
        return wind
    if callable(wind):
        return Wind.from_function(wind)
    return Wind.constant(wind)


@dataclass(frozen=True)
class OneMinusCosineGust:
    """A discrete "1 − cosine" gust on a steady wind, uniform in space: the air velocity in ``{s}``

        ``w_s(t) = base + amplitude · ½ (1 − cos(2π (t − start) / length))``  for
        ``start ≤ t ≤ start + length``, and ``base`` outside,

    rising smoothly from the steady wind to ``base + amplitude`` at mid-gust and back (the
    discrete-gust shape of the airworthiness standards, here as a function of time). base,
    amplitude : (3,) [m/s] in ``{s}``; start [s]; length [s] > 0, the gust's duration.

    A wind field ``f(p_s, t)`` (:meth:`Wind.from_function`) written with CasADi-aware operations,
    so the Pinocchio path, the closed form and the compiled step (:mod:`mavpin.compiled_step`)
    all take it. Use it as ``wind=OneMinusCosineGust(...)``.
    """

    amplitude: tuple = (3.0, 0.0, 0.0)
    start: float = 1.0
    length: float = 1.0
    base: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for name in ("amplitude", "base"):
            x = np.asarray(getattr(self, name), dtype=float)
            if x.shape != (3,) or not np.all(np.isfinite(x)):
                raise ValueError(f"gust: {name} = {getattr(self, name)!r}; give three finite numbers [m/s] in {{s}}")
            object.__setattr__(self, name, tuple(float(e) for e in x))
        if not (np.isfinite(self.start) and np.isfinite(self.length) and self.length > 0):
            raise ValueError(f"gust: start = {self.start!r} s, length = {self.length!r} s; the start must be "
                             "finite and the length a finite number > 0 [s]")

    def shape(self, t):
        """The gust factor ``½ (1 − cos(2π (t − start)/length))`` inside the gust, 0 outside."""
        o = ops(t)
        s = (t - self.start) / self.length
        inside = o.if_else(s >= 0, o.if_else(s <= 1, 1.0, 0.0), 0.0)
        return inside * 0.5 * (1 - o.cos(2 * np.pi * s))

    def __call__(self, p_s, t):
        o = ops(p_s, t)
        g = self.shape(t)
        return o.vec(*[b + a * g for a, b in zip(self.amplitude, self.base)])


__all__ = ["Wind", "WindFunction", "as_wind", "OneMinusCosineGust"]


WIND_FIELD = "field"
"""What a trajectory file's ``meta["wind"]`` says of a wind field (a function cannot be stored)."""


def wind_meta(wind) -> list[float] | str | None:
    """How a run's wind is recorded in a trajectory's ``meta["wind"]``: ``None`` (still air), the
    constant ``[w_x, w_y, w_z]`` [m/s] in ``{s}``, or :data:`WIND_FIELD` for a function of
    position and time, which no file can hold."""
    if wind is None:
        return None
    w = as_wind(wind)
    if not w.is_constant:
        return WIND_FIELD
    return None if not np.any(w.velocity) else [float(x) for x in w.velocity]


def wind_from_meta(value, where: str = "meta['wind']") -> Wind | None:
    """The wind a trajectory file records (:func:`wind_meta`); raises :class:`ValueError` for a
    wind field (it has to be given again from Python) or a malformed entry (the value is not
    echoed)."""
    if value is None:
        return None
    if value == WIND_FIELD:
        raise ValueError(f"{where}: the run flew in a wind field f(p, t), which a file cannot hold; "
                         "replay it from Python: mavpin.simulate(vehicle, trajectory, wind=f)")
    try:
        w = np.array(value, dtype=float)
    except (TypeError, ValueError):
        w = None
    if w is None or w.shape != (3,) or not np.all(np.isfinite(w)):
        raise ValueError(f"{where}: expected null, {WIND_FIELD!r} or three finite numbers [m/s] in {{s}}")
    return Wind.constant(w)
