"""JSON output of every ``--json`` option and of the report record.

JSON has no literal for infinity or NaN (Python's ``json`` would write ``Infinity`` / ``NaN``, which
strict parsers reject). Every non-finite float is written as the string ``"inf"``, ``"-inf"`` or
``"nan"`` — the encoding ``sfc-verify model --json`` uses for absent limits — and the text is
produced with ``allow_nan=False``, so no non-standard literal can slip through.
"""

from __future__ import annotations

import json
import math
from dataclasses import field, fields
from typing import Any

import numpy as np


def encode(obj: Any) -> Any:
    """``obj`` with numpy values as Python numbers/lists and non-finite floats as strings."""
    if isinstance(obj, dict):
        return {k: encode(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [encode(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return encode(obj.tolist())
    if isinstance(obj, np.generic):
        return encode(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def dumps(obj: Any, indent: int | None = 1) -> str:
    """Standard JSON text of ``obj`` (see the module docstring)."""
    return json.dumps(encode(obj), indent=indent, allow_nan=False)


def omit_if_none(**kw: Any) -> Any:
    """A dataclass field left out of :meth:`JsonRecord.to_dict` while it is None."""
    return field(metadata={"omit_if_none": True}, **kw)


def as_json(value: Any) -> Any:
    """JSON-able form of a typed record: objects with ``to_dict()`` through it, containers
    element-wise, numpy values as Python ones."""
    if hasattr(value, "to_dict") and not isinstance(value, type):
        return value.to_dict()
    if isinstance(value, dict):
        return {k: as_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [as_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


class JsonRecord:
    """Mixin of the typed record's dataclasses: ``to_dict()`` maps each field, in declaration order,
    to its JSON form (fields made with :func:`omit_if_none` are left out while None)."""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            if v is None and f.metadata.get("omit_if_none"):
                continue
            out[f.name] = as_json(v)
        return out
