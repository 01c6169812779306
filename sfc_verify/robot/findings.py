"""Collect every problem and warning of one input before reporting them, instead of stopping at
the first."""

from __future__ import annotations

from pathlib import Path

from sfc_verify.errors import InputError, InputErrors
from sfc_verify.warn import InputWarning


class Findings:
    """Errors and warnings found in one input (``source``: the file they are about by default)."""

    def __init__(self, source: str | Path) -> None:
        self.source = source
        self.errors: list[InputError] = []
        self.warnings: list[InputWarning] = []

    def error(self, element: str, problem: str, source: str | Path | None = None) -> None:
        self.errors.append(InputError(self.source if source is None else source, element, problem))

    def warn(self, element: str, problem: str, code: str, source: str | Path | None = None) -> None:
        self.warnings.append(
            InputWarning.of(self.source if source is None else source, element, problem, code)
        )

    def add(self, exc: InputError) -> None:
        self.errors.extend(getattr(exc, "errors", (exc,)))

    def raise_errors(self) -> None:
        """Raise every error found so far (one :class:`InputError`, or :class:`InputErrors` for
        several); do nothing when there is none."""
        if len(self.errors) == 1:
            raise self.errors[0]
        if self.errors:
            raise InputErrors(self.errors)
