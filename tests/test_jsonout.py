"""JSON output (sfc_verify/jsonout.py): standard JSON, non-finite numbers as strings."""

from __future__ import annotations

import json
import math

import numpy as np

from sfc_verify.jsonout import dumps, encode


def _strict(text: str):
    def reject(name):
        raise ValueError(f"non-standard literal {name}")

    return json.loads(text, parse_constant=reject)


def test_non_finite_numbers_become_strings():
    doc = {
        "a": math.inf,
        "b": [-math.inf, math.nan, 1.5],
        "c": np.float64("nan"),
        "d": np.array([1.0, np.inf]),
        "e": (np.int64(3), None, "x", True),
    }
    got = _strict(dumps(doc))
    assert got == {
        "a": "inf",
        "b": ["-inf", "nan", 1.5],
        "c": "nan",
        "d": [1.0, "inf"],
        "e": [3, None, "x", True],
    }


def test_finite_values_unchanged():
    doc = {"x": [0.1, 2, "s", None, False], "y": {"z": 1e-300}}
    assert encode(doc) == doc
    assert _strict(dumps(doc)) == doc
