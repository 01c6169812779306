"""Number and text formatting shared by the Markdown and LaTeX renderers."""

from __future__ import annotations

import math
from typing import Any


def num(x: Any, digits: int = 6) -> str:
    """A number with ``digits`` significant digits; None -> an em dash; strings pass through."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return f"{x:.{digits}g}"


def enclosure(lo: Any, hi: Any, digits: int = 6) -> str:
    return f"[{num(lo, digits)}, {num(hi, digits)}]"


_TEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
        "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "—": "---", "∞": r"$\infty$",
        "−": "-", "≥": r"$\geq$", "≤": r"$\leq$", "γ": r"$\gamma$", "κ": r"$\kappa$", "λ": r"$\lambda$",
        "°": r"$^\circ$", "Δ": r"$\Delta$", "ω": r"$\omega$", "α": r"$\alpha$", "ζ": r"$\zeta$",
        "ρ": r"$\rho$", "φ": r"$\varphi$", "δ": r"$\delta$", "β": r"$\beta$", "·": r"$\cdot$", "×": r"$\times$",
        "→": r"$\to$", "≈": r"$\approx$", "<": r"$<$", ">": r"$>$", "|": r"$|$"}


def tex(s: Any) -> str:
    """Escape text for LaTeX (numbers are formatted with :func:`num` first)."""
    if not isinstance(s, str):
        s = num(s)
    return "".join(_TEX.get(ch, ch) for ch in s)
