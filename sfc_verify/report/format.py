"""Number and text formatting shared by the Markdown and LaTeX renderers."""

from __future__ import annotations

import math
from typing import Any

#: Record keys whose values change from run to run (timestamps, wall times, the machine): kept out
#: of the rendered Markdown/LaTeX (except the generation time in the subtitle), ignored when records
#: are compared; the JSON keeps them.
VOLATILE_KEYS = frozenset(
    {
        "generated_at",
        "seconds",
        "wall_s",
        "compile_s",
        "run_s",
        "elapsed_s",
        "timings",
        "wall_time_s",
        "compile_time_s",
        "build_time_s",
        "platform",
        "kernel_cache",
    }
)


def num(x: Any, digits: int = 6) -> str:
    """A number with ``digits`` significant digits; None -> an em dash; strings pass through."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        if x in (
            "nan",
            "inf",
            "-inf",
        ):  # non-finite numbers are stored as strings in the JSON record
            x = float(x)
        else:
            return x
    x = float(x)
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return f"{x:.{digits}g}"


def enclosure(lo: Any, hi: Any, digits: int = 6) -> str:
    return f"[{num(lo, digits)}, {num(hi, digits)}]"


_TEX = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "—": "---",
    "∞": r"$\infty$",
    "−": "-",
    "≥": r"$\geq$",
    "≤": r"$\leq$",
    "γ": r"$\gamma$",
    "κ": r"$\kappa$",
    "λ": r"$\lambda$",
    "°": r"$^\circ$",
    "Δ": r"$\Delta$",
    "ω": r"$\omega$",
    "α": r"$\alpha$",
    "ζ": r"$\zeta$",
    "ρ": r"$\rho$",
    "φ": r"$\varphi$",
    "δ": r"$\delta$",
    "β": r"$\beta$",
    "·": r"$\cdot$",
    "×": r"$\times$",
    "→": r"$\to$",
    "≈": r"$\approx$",
    "<": r"$<$",
    ">": r"$>$",
    "|": r"$|$",
    "∈": r"$\in$",
    "∪": r"$\cup$",
    "…": r"\ldots{}",
    "³": r"$^3$",
    "²": r"$^2$",
    "′": "'",
    "’": "'",
    "“": "``",
    "”": "''",
    "–": "--",
    "η": r"$\eta$",
    "σ": r"$\sigma$",
    "θ": r"$\theta$",
    "π": r"$\pi$",
    "≠": r"$\neq$",
    "±": r"$\pm$",
    "µ": r"$\mu$",
    "μ": r"$\mu$",
    "ϕ": r"$\phi$",
    "Φ": r"$\Phi$",
    "ε": r"$\varepsilon$",
    "̃": "~",
    "̇": "'",
}


def tex(s: Any) -> str:
    """Escape text for LaTeX (numbers are formatted with :func:`num` first)."""
    if not isinstance(s, str):
        s = num(s)
    out = []
    for ch in s:
        if ch in _TEX:
            out.append(_TEX[ch])
        elif ch in "\n\r\t":  # a line break inside \title{} or \textbf{} is a LaTeX error
            out.append(" ")
        elif ord(ch) < 32 or ord(ch) == 127:  # control characters: visible, never raw
            out.append(f"[U+{ord(ch):04X}]")
        elif ord(ch) < 128:
            out.append(ch)
        else:  # not silently dropped: visible in the PDF as its code point
            out.append(f"[U+{ord(ch):04X}]")
    return "".join(out)
