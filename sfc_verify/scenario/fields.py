"""Typed reading of TOML values: every scenario parser reads numbers, strings and tables through
these, so that a wrong type, a non-finite number or an unknown key is an :class:`InputError` naming
the file and the key, never a TypeError.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError

#: Angle units accepted in scenarios and their factor to radians.
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}


def check_keys(
    table: dict,
    allowed: set[str] | frozenset[str],
    source: Path | str,
    where: str,
    required: set[str] | frozenset[str] = frozenset(),
) -> None:
    """Unknown or missing keys in ``table`` (a TOML table at ``where``) are an InputError."""
    if not isinstance(table, dict):
        raise InputError(source, where, f"must be a table, got {table!r}")
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise InputError(
            source,
            f"{where}.{unknown[0]}" if where else unknown[0],
            f"unknown key (allowed: {', '.join(sorted(allowed))})"
            if allowed
            else f"unknown key ([{where}] takes no keys)",
        )
    missing = sorted(set(required) - set(table))
    if missing:
        raise InputError(
            source, f"{where}.{missing[0]}" if where else missing[0], "required key is missing"
        )


def number(
    value: Any, source: Path | str, key: str, positive: bool = False, nonneg: bool = False
) -> float:
    """A finite float from TOML (bool rejected), optionally > 0 or >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(source, key, f"expected a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(source, key, f"{value!r} is not a finite number")
    if positive and not x > 0:
        raise InputError(source, key, f"must be > 0, got {x:g}")
    if nonneg and not x >= 0:
        raise InputError(source, key, f"must be >= 0, got {x:g}")
    return x


def choice(value: Any, choices: Any, source: Path | str, key: str) -> str:
    """One of the strings ``choices`` (any container of str); a non-string value (a list, a table, a
    number) is an InputError like any other wrong value, never a TypeError."""
    if not isinstance(value, str) or value not in choices:
        raise InputError(
            source, key, f"{value!r} is not one of {', '.join(repr(c) for c in choices)}"
        )
    return value


def text(value: Any, source: Path | str, key: str, nonempty: bool = False) -> str:
    """A TOML string (other types are not silently converted)."""
    if not isinstance(value, str):
        raise InputError(source, key, f"expected a string, got {value!r}")
    if nonempty and not value.strip():
        raise InputError(source, key, "must not be empty")
    return value


def vector(
    value: Any,
    n: int | None,
    source: Path | str,
    key: str,
    positive: bool = False,
    nonneg: bool = False,
) -> np.ndarray:
    """A list of finite numbers of length n (any non-zero length when n is None)."""
    if not isinstance(value, list):
        raise InputError(source, key, f"expected a list of numbers, got {value!r}")
    if n is None and not value:
        raise InputError(
            source, key, "expected at least one value (one per joint), got an empty list"
        )
    if n is not None and len(value) != n:
        raise InputError(source, key, f"expected {n} values (one per joint), got {len(value)}")
    return np.array(
        [number(v, source, f"{key}[{i}]", positive, nonneg) for i, v in enumerate(value)]
    )


def subtable(value: Any, source: Path, key: str) -> dict:
    """A sub-table (``None``: absent, an empty one); any other value is an InputError."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise InputError(source, key, "must be a table")
    return value


def diag(value: Any, n: int, source: Path, key: str, **kw) -> np.ndarray:
    """A per-joint list, or one number meaning the same value on every joint."""
    if isinstance(value, list):
        return vector(value, n, source, key, **kw)
    return np.full(n, number(value, source, key, **kw))


def integer(value: Any, source: Path, key: str, minimum: int, maximum: int | None = None) -> int:
    """An integer (bool rejected) in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(source, key, f"expected an integer, got {value!r}")
    if value < minimum:
        raise InputError(source, key, f"must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise InputError(source, key, f"must be <= {maximum}, got {value}")
    return value


def boolean(value: Any, source: Path, key: str) -> bool:
    if not isinstance(value, bool):
        raise InputError(source, key, f"expected true or false, got {value!r}")
    return value
