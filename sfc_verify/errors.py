"""Errors raised for bad user input.

Every input problem (URDF, scenario, fuzzy specification) is an :class:`InputError` naming the file,
the element or key, and the problem. The CLI prints it without a traceback and exits with code 2.
"""

from __future__ import annotations

from collections.abc import Sequence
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


class InputErrors(InputError):
    """Several problems of one input, reported together (each an :class:`InputError`).

    ``str()`` is the first problem followed by how many more there are; ``errors`` holds all of
    them, and the CLI prints each as its own ``sfc-verify: error:`` line.
    """

    def __init__(self, errors: Sequence[InputError]) -> None:
        if not errors:
            raise ValueError("InputErrors needs at least one error")
        self.errors = tuple(errors)
        first = self.errors[0]
        more = len(self.errors) - 1
        super().__init__(
            first.source,
            first.element,
            first.problem + (f" (and {more} more problem{'s' * (more > 1)})" if more else ""),
        )
