"""Output folders given on the command line (``report --out``, ``sfc --plot``, ``simulate
--plots``).

They are checked before any work is done, so that a bad folder is an InputError (exit 2) in a
second, not a traceback after minutes of analysis, and nothing is created when the check fails.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from sfc_verify.errors import InputError


def nearest_existing(path: Path) -> Path:
    """The path itself or its nearest existing ancestor."""
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output_dir(path: str | Path, option: str) -> Path:
    """``path`` if it is a writable directory or can be created as one; creates nothing.

    Raises:
        InputError: ``path`` (or an ancestor) is a file, or the folder that would hold it is not
            writable.
    """
    out = Path(path)
    if str(path).strip() == "":
        raise InputError(option, "", "the output folder is empty")
    anchor = nearest_existing(out)
    if not anchor.is_dir():
        what = (
            "is a file, not a folder"
            if anchor == out.absolute()
            else f"cannot be created: {anchor} is a file"
        )
        raise InputError(out, option, what)
    try:  # os.access is not enough (root, read-only or virtual file systems): try it
        os.rmdir(tempfile.mkdtemp(dir=anchor, prefix=".sfc-verify-probe-"))
    except OSError as exc:
        raise InputError(out, option, f"cannot be written: {anchor}: {exc.strerror}") from None
    return out
