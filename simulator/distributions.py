"""Distributions written as small TOML tables, for population specs (:mod:`simulator.population`).

A value in a spec is either a constant (``snr_db = 20``, ``model = "two_axle"``, ``continuous = false``) or
a table with exactly one kind::

    span_m = {uniform = [10, 60]}                         # U(low, high)
    mass_kg = {loguniform = [2000, 8000]}                 # exp U(ln low, ln high)
    temperature_c = {normal = [12, 6], clip = [-10, 35]}  # N(mean, sd), clipped to [lo, hi] by redrawing
    spans = {integers = [1, 3]}                           # integers low … high, both included
    track_class = {choice = ["A", "B", "C"], weights = [0.5, 0.3, 0.2]}

:func:`wrap_constants` turns the constants of a parsed spec into ``{value = …}`` tables so that the spec binds
to dataclasses whose distribution fields are typed :class:`Dist`; the binding then rejects unknown kinds
with the file and key, and :meth:`Dist._validate` checks each table's numbers.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NoReturn, cast

import numpy as np

from shm.config import param

__all__ = ["Dist", "const", "wrap_constants"]

Err = Callable[[str, str], NoReturn]
"""The checker :func:`shm.config.bind` hands to ``_validate``: reports a bad key and raises."""

_KINDS = ("value", "uniform", "loguniform", "normal", "integers", "choice")
_MAX_REDRAWS = 1000
"""Clipped normal: redraws before giving up (a clip window far in the tail is a spec error)."""


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


@dataclass(frozen=True)
class Dist:
    """One distribution; exactly one of ``value``, ``uniform``, ``loguniform``, ``normal``, ``integers``,
    ``choice`` is given."""

    value: Any = param(None, doc="a constant (number, string or boolean)")
    uniform: tuple[float, float] | None = param(None, doc="[low, high]: uniform")
    loguniform: tuple[float, float] | None = param(None, doc="[low, high], both > 0: log-uniform")
    normal: tuple[float, float] | None = param(None, doc="[mean, standard deviation]: normal")
    clip: tuple[float, float] | None = param(None, doc="normal only: [lo, hi], values outside are redrawn")
    integers: tuple[int, int] | None = param(None, doc="[low, high]: integers, both ends included")
    choice: tuple[Any, ...] | None = param(None, doc="values to choose from")
    weights: tuple[float, ...] | None = param(None, ge=0.0, doc="choice only: relative weights")

    @property
    def kind(self) -> str:
        return next(k for k in _KINDS if getattr(self, k) is not None)

    def _validate(self, err: Err) -> None:
        given = [k for k in _KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            err(given[1] if given else "value", f"give exactly one of {', '.join(_KINDS)}; got "
                f"{', '.join(given) or 'none'}")
        kind = given[0]
        if self.clip is not None and kind != "normal":
            err("clip", "applies to normal only")
        if self.weights is not None and kind != "choice":
            err("weights", "applies to choice only")
        if kind == "value" and not (_is_number(self.value) or isinstance(self.value, str | bool)):
            err("value", f"expected a number, string or boolean, got {self.value!r}")
        for k in ("uniform", "loguniform", "integers"):
            lo_hi = getattr(self, k)
            if lo_hi is not None and not lo_hi[0] <= lo_hi[1]:
                err(k, f"needs low <= high, got {list(lo_hi)}")
        if self.loguniform is not None and not self.loguniform[0] > 0:
            err("loguniform", f"needs low > 0, got {self.loguniform[0]}")
        if self.normal is not None and not self.normal[1] >= 0:
            err("normal", f"needs a standard deviation >= 0, got {self.normal[1]}")
        if self.clip is not None and not self.clip[0] <= self.clip[1]:
            err("clip", f"needs lo <= hi, got {list(self.clip)}")
        if self.clip is not None and self.normal is not None and not (
                self.clip[0] <= self.normal[0] <= self.clip[1]):
            err("clip", f"must contain the mean {self.normal[0]}, got {list(self.clip)}")
        if self.choice is not None:
            if not self.choice:
                err("choice", "needs at least one value")
            if any(not (_is_number(c) or isinstance(c, str | bool)) for c in self.choice):
                err("choice", f"values must be numbers, strings or booleans, got {list(self.choice)}")
            if self.weights is not None:
                if len(self.weights) != len(self.choice):
                    err("weights", f"needs one weight per choice ({len(self.choice)}), got {len(self.weights)}")
                if not sum(self.weights) > 0:
                    err("weights", "must not all be zero")

    def values(self) -> tuple[Any, ...]:
        """Every value a discrete distribution can give (``value``, ``choice``, ``integers``); else ``()``."""
        if self.value is not None:
            return (self.value,)
        if self.choice is not None:
            return tuple(c for c, w in zip(self.choice, self.weights or (1.0,) * len(self.choice), strict=True)
                         if w > 0)
        if self.integers is not None:
            return tuple(range(self.integers[0], self.integers[1] + 1))
        return ()

    def support(self) -> tuple[float, float] | None:
        """``(min, max)`` of the values it can give when they are numbers (±inf for an unclipped normal);
        ``None`` for strings or booleans."""
        if self.uniform is not None:
            return self.uniform
        if self.loguniform is not None:
            return self.loguniform
        if self.normal is not None:
            if self.clip is not None:
                return self.clip
            return (self.normal[0], self.normal[0]) if self.normal[1] == 0 else (-math.inf, math.inf)
        vals = self.values()
        if not vals or not all(_is_number(v) for v in vals):
            return None
        return (min(vals), max(vals))

    def is_integer(self) -> bool:
        """Every value it can give is an integer."""
        vals = self.values()
        return bool(vals) and all(isinstance(v, int) and not isinstance(v, bool) for v in vals)

    def is_boolean(self) -> bool:
        vals = self.values()
        return bool(vals) and all(isinstance(v, bool) for v in vals)

    def draw(self, rng: np.random.Generator) -> Any:
        """One value; the generator is advanced by the same amount whatever the value."""
        if self.value is not None:
            return self.value
        if self.uniform is not None:
            return float(rng.uniform(*self.uniform))
        if self.loguniform is not None:
            lo, hi = self.loguniform
            return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
        if self.normal is not None:
            mean, sd = self.normal
            lo, hi = self.clip or (-math.inf, math.inf)
            for _ in range(_MAX_REDRAWS):
                x = float(rng.normal(mean, sd))
                if lo <= x <= hi:
                    return x
            raise ValueError(f"normal {list(self.normal)} gave no value inside clip {list(self.clip or ())} in "
                             f"{_MAX_REDRAWS} draws")
        if self.integers is not None:
            return int(rng.integers(self.integers[0], self.integers[1] + 1))
        assert self.choice is not None
        p = None
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
            p = w / w.sum()
        return self.choice[int(rng.choice(len(self.choice), p=p))]


def const(value: Any) -> Dist:
    """A constant distribution (for defaults)."""
    return Dist(value=value)


def _dist_in(tp: Any) -> bool:
    return tp is Dist or (typing.get_origin(tp) in (typing.Union, types.UnionType) and Dist in typing.get_args(tp))


def wrap_constants(cls: type, data: Any) -> Any:
    """``data`` (a parsed table for dataclass ``cls``) with every constant given for a :class:`Dist` field (also
    inside nested dataclasses and ``dict[str, Dist]`` tables) written as ``{value = …}``."""
    if not isinstance(data, dict):
        return data
    hints = typing.get_type_hints(cls)
    out = dict(data)
    for f in dataclasses.fields(cls):
        if f.name not in out:
            continue
        tp, v = hints[f.name], out[f.name]
        if _dist_in(tp):
            out[f.name] = v if isinstance(v, dict) else {"value": v}
        elif typing.get_origin(tp) is dict and typing.get_args(tp)[1] is Dist and isinstance(v, dict):
            out[f.name] = {k: x if isinstance(x, dict) else {"value": x} for k, x in v.items()}
        else:
            inner = [a for a in (typing.get_args(tp) or (tp,)) if dataclasses.is_dataclass(a)]
            if inner:
                out[f.name] = wrap_constants(cast(type, inner[0]), v)  # a type: taken from a type hint's args
    return out
