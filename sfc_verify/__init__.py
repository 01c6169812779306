"""sfc-verify: check the sufficient stability conditions of the sectorial-fuzzy + adaptive-NN
tracking controller (Pizarro-Lerma et al., Mathematics 2025, 13, 977) for a given arm, gains and
trajectory, and validate the verdict by closed-loop simulation.

Python API (see :mod:`sfc_verify.api`): ``verify``, ``simulate``, ``robot_constants`` and
``load`` take a scenario as a path, TOML text or a dict, and return typed results with
``to_dict()``.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"
__all__ = ["__version__", "load", "robot_constants", "simulate", "verify"]


def __getattr__(name: str) -> Any:
    """The API functions, imported on first use (``import sfc_verify`` stays light for the CLI)."""
    if name in ("load", "robot_constants", "simulate", "verify"):
        from sfc_verify import api

        return getattr(api, name)
    raise AttributeError(f"module 'sfc_verify' has no attribute {name!r}")
