"""Warnings: input that is legal but suspicious.

A warning names its origin like an :class:`~sfc_verify.errors.InputError` does (the file, the
element or key, the problem) and carries a short stable ``code`` so that programs reading ``--json``
can filter it. The stages that find something suspicious return warnings with their results (they
never print); the commands print them on stderr as ``sfc-verify: warning: FILE: ELEMENT:
problem``, list them under ``warnings`` in every ``--json`` record and in a box of the report.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sfc_verify.errors import one_line


@dataclass(frozen=True)
class InputWarning:
    """One warning.

    Args:
        source: the file (or option, such as ``--lock``) the input came from.
        element: the element or key concerned (for example ``joint 'elbow' <limit>``); may be empty.
        problem: what is suspicious and what it means for the analysis, in one sentence.
        code: a stable identifier (``urdf.placeholder-effort``, ``trajectory.velocity-limit``, ...).
    """

    source: str
    element: str
    problem: str
    code: str

    @classmethod
    def of(cls, source: str | Path | None, element: str, problem: str, code: str) -> InputWarning:
        return cls("<input>" if source is None else str(source), element, problem, code)

    def __str__(self) -> str:  # one line, like InputError (a joint name may hold a newline)
        src, elem, prob = (one_line(x) for x in (self.source, self.element, self.problem))
        return (f"{src}: {elem}: " if elem else f"{src}: ") + prob

    def to_dict(self) -> dict[str, Any]:
        return {
            "code": self.code,
            "source": self.source,
            "element": self.element,
            "message": self.problem,
        }


def unique(warnings: Iterable[InputWarning]) -> tuple[InputWarning, ...]:
    """The warnings in first-seen order without repetitions."""
    seen: dict[InputWarning, None] = {}
    for w in warnings:
        seen.setdefault(w, None)
    return tuple(seen)


def emit(warnings: Iterable[InputWarning], stream: Any = None) -> None:
    """Print each warning as ``sfc-verify: warning: SOURCE: ELEMENT: problem`` on ``stream``
    (default: standard error)."""
    import sys

    out = sys.stderr if stream is None else stream
    for w in unique(warnings):
        out.write(f"sfc-verify: warning: {w}\n")  # one write: a Ctrl-C cannot split the line


def to_json(warnings: Iterable[InputWarning]) -> list[dict[str, Any]]:
    """The ``warnings`` list of a ``--json`` record."""
    return [w.to_dict() for w in unique(warnings)]
