"""JSON output of every ``--json`` option and of the report record.

JSON has no literal for infinity or NaN (Python's ``json`` would write ``Infinity`` / ``NaN``, which
strict parsers reject). Every non-finite float is written as the string ``"inf"``, ``"-inf"`` or
``"nan"`` — the encoding ``sfc-verify model --json`` uses for absent limits — and the text is
produced with ``allow_nan=False``, so no non-standard literal can slip through.
"""

from __future__ import annotations

import json
import math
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
