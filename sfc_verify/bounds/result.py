"""The one result type every bound method returns, and the method registry.

A :class:`BoundResult` encloses one constant: ``lower <= true value <= upper``. Which end is
rigorous depends on the constant's direction: for a supremum (every constant but lambda_min{M})
``upper`` comes from a rigorous method and ``lower`` is a value attained at a witness point; for the
infimum lambda_min{M} the roles swap. ``value`` is always the end a sufficient condition may safely
use (``upper`` for a supremum, ``lower`` for lambda_min). A ``sampled`` result has no rigorous end:
its safe end is ``None`` (JSON ``null``), ``value`` is the sampled estimate and ``certified`` is
False.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

#: Method names, in order of preference.
METHODS = ("closed_form", "interval", "sos", "sampled")


@dataclass(frozen=True)
class BoundResult:
    """Enclosure of one constant.

    Attributes:
        value: the number a sufficient condition should use (the rigorous end when certified).
        lower, upper: the enclosure (``None`` on the side no method bounded).
        unit: SI unit of the constant.
        method: ``closed_form`` | ``interval`` | ``sos`` | ``sampled`` (or ``derived(<...>)`` for
            constants computed from others by a monotone formula).
        certified: True when the safe end is rigorous (ball arithmetic, exact certificate).
        seconds: wall time spent on this constant (s).
        note: a short remark (tolerance not met, budget exhausted, how it was derived).
        sense: ``max`` (a supremum: upper is the rigorous end) or ``min`` (an infimum).
    """

    value: float
    lower: float | None
    upper: float | None
    unit: str
    method: str
    certified: bool
    seconds: float
    note: str = ""
    sense: str = "max"

    @property
    def rel_gap(self) -> float:
        """(upper - lower) / max(|lower|, |upper|); inf when one end is missing."""
        if self.lower is None or self.upper is None:
            return math.inf
        scale = max(abs(self.lower), abs(self.upper))
        return 0.0 if scale == 0 else (self.upper - self.lower) / scale

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict: value, lower, upper, unit, method, certified, seconds (+ note when
        set)."""
        d = asdict(self)
        d.pop("sense")
        if not d["note"]:
            d.pop("note")
        return d

    def with_(self, **changes: Any) -> BoundResult:
        """A copy with fields replaced."""
        return BoundResult(**{**asdict(self), **changes})


def make_result(
    sense: str,
    lower: float | None,
    upper: float | None,
    unit: str,
    method: str,
    certified: bool,
    seconds: float,
    note: str = "",
) -> BoundResult:
    """Build a result; ``value`` is the safe end (upper for ``max``, lower for ``min``) when
    certified, otherwise the best sampled estimate."""
    if sense not in ("max", "min"):
        raise ValueError(f"sense must be 'max' or 'min', got {sense!r}")
    if certified:
        value = upper if sense == "max" else lower
        if value is None:
            raise ValueError("a certified result needs its rigorous end")
    else:
        value = lower if sense == "max" else upper
        if sense == "max":
            upper = None
        else:
            lower = None
    if value is None:
        raise ValueError("a result needs a value (its estimate)")
    return BoundResult(
        value=float(value),
        lower=None if lower is None else float(lower),
        upper=None if upper is None else float(upper),
        unit=unit,
        method=method,
        certified=bool(certified),
        seconds=float(seconds),
        note=note,
        sense=sense,
    )


#: name -> callable(problem, rel_tol, budget_s) -> BoundResult | None (None: method does not apply).
_REGISTRY: dict[str, Callable[..., BoundResult | None]] = {}


def register(
    name: str,
) -> Callable[[Callable[..., BoundResult | None]], Callable[..., BoundResult | None]]:
    """Decorator registering a bound method under ``name`` (one of :data:`METHODS`)."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}")

    def deco(fn: Callable[..., BoundResult | None]) -> Callable[..., BoundResult | None]:
        _REGISTRY[name] = fn
        return fn

    return deco


def method(name: str) -> Callable[..., BoundResult | None]:
    """The registered implementation of ``name``."""
    if name not in _REGISTRY:
        raise KeyError(f"bound method {name!r} is not registered (have: {sorted(_REGISTRY)})")
    return _REGISTRY[name]


def registered() -> list[str]:
    """Registered method names, in :data:`METHODS` order."""
    return [m for m in METHODS if m in _REGISTRY]
