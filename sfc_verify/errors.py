"""Errors raised for bad user input.

Every input problem (URDF, scenario, fuzzy specification, output folder) is an :class:`InputError`
naming the file, the element or key, and the problem. The CLI prints it on one line without a
traceback and exits with code 2. A :class:`LimitError` is an input beyond a stated limit of the
toolkit (a size, a nesting depth, a magnitude); it says which limit, and how to raise it when it
can be raised.
"""

from __future__ import annotations

import unicodedata
from collections.abc import Sequence
from pathlib import Path

#: Unicode categories escaped in messages: controls (Cc), format characters such as the bidi
#: overrides (Cf), line/paragraph separators (Zl, Zp) and lone surrogates from undecodable file
#: names (Cs).
_BREAKING_CATEGORIES = {"Cc", "Cf", "Zl", "Zp", "Cs"}
_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def one_line(text: str) -> str:
    """``text`` with every character that would end or garble a terminal line escaped.

    Newline, carriage return and tab become ``\\n``, ``\\r``, ``\\t``; other control characters
    (ESC, BEL, NUL, DEL, the C1 range), format characters (bidi overrides), U+2028/U+2029 and
    lone surrogates become ``\\xNN`` / ``\\uNNNN``; other characters stay as they are. So a key
    or a joint name holding a newline (legal in TOML and XML) can never spread an error over
    several lines or move the terminal's cursor.
    """
    if text.isprintable():
        return text
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif unicodedata.category(ch) in _BREAKING_CATEGORIES:
            code = ord(ch)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")
        else:
            out.append(ch)
    return "".join(out)


class InputError(ValueError):
    """Bad user input.

    Args:
        source: the file (or other origin) the input came from.
        element: the element, key or field at fault (for example ``joint 'elbow'`` or
            ``[gains.sfc_nn].gamma``); may be empty.
        problem: what is wrong, in one sentence.

    ``str(error)`` is ``SOURCE: ELEMENT: PROBLEM`` on one line: control characters in any part
    (a file name, a key or a joint name with a newline) are escaped by :func:`one_line`; the
    attributes keep the parts as given.
    """

    def __init__(self, source: str | Path | None, element: str, problem: str) -> None:
        self.source = str(source) if source is not None else "<input>"
        self.element = element
        self.problem = problem
        src, elem, prob = (one_line(str(x)) for x in (self.source, element, problem))
        where = f"{src}: {elem}: " if elem else f"{src}: "
        super().__init__(where + prob)


class LimitError(InputError):
    """An input beyond a stated limit of the toolkit (file size, nesting depth, magnitude, ...).

    Args:
        source, element: as for :class:`InputError`.
        problem: what exceeds the limit (for example ``nested 5000 deep``).
        limit: the limit in words (for example ``at most 64 levels of nested arrays/tables``).
        hint: how to raise the limit, or why it cannot be raised; may be empty.
    """

    def __init__(
        self, source: str | Path | None, element: str, problem: str, limit: str, hint: str = ""
    ) -> None:
        self.limit = limit
        self.hint = hint
        text = f"{problem}; limit: {limit}" + (f" ({hint})" if hint else "")
        super().__init__(source, element, text)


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
