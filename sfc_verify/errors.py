"""Errors raised for bad user input.

Every input problem (URDF, scenario, fuzzy specification) is an :class:`InputError` naming the file,
the element or key, and the problem. The CLI prints it without a traceback and exits with code 2.
"""

from __future__ import annotations

from pathlib import Path


class InputError(ValueError):
    """Bad user input.

    Args:
        source: the file (or other origin) the input came from.
        element: the element, key or field at fault (for example ``joint 'elbow'`` or
            ``[gains.sfc_nn].gamma``); may be empty.
        problem: what is wrong, in one sentence.
    """

    def __init__(self, source: str | Path | None, element: str, problem: str) -> None:
        self.source = str(source) if source is not None else "<input>"
        self.element = element
        self.problem = problem
        where = f"{self.source}: {element}: " if element else f"{self.source}: "
        super().__init__(where + problem)
