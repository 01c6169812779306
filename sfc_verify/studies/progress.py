"""A progress bar on stderr for long studies.

On a terminal the bar is redrawn in place (``\\r``); otherwise (a log file, CI) a line is written at
most every ``interval_s`` seconds and at the end, so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """``Progress(total, "sweep")``; call :meth:`advance` per finished run, :meth:`close` at the
    end."""

    def __init__(
        self,
        total: int,
        label: str,
        stream: TextIO | None = None,
        enabled: bool = True,
        interval_s: float = 5.0,
        width: int = 30,
    ) -> None:
        self.total = max(0, total)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and self.total > 0
        self.interval_s = interval_s
        self.width = width
        self.done = 0
        self.t0 = time.perf_counter()
        self._last = -1e9
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def line(self) -> str:
        """The current status line, e.g. ``sweep [#####.....] 32/64 runs, 5.1 runs/s, ETA 6 s``."""
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        elapsed = time.perf_counter() - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        eta_s = f", ETA {eta:.0f} s" if self.done < self.total and rate > 0 else ""
        return (
            f"{self.label} [{'#' * filled}{'.' * (self.width - filled)}] "
            f"{self.done}/{self.total} runs, {rate:.2f} runs/s, {elapsed:.0f} s{eta_s}"
        )

    def advance(self, k: int = 1) -> None:
        self.done = min(self.total, self.done + k)
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._tty:
            if now - self._last >= 0.1 or self.done == self.total:
                self.stream.write("\r" + self.line())
                self.stream.flush()
                self._last = now
        elif now - self._last >= self.interval_s and self.done < self.total:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._last = now

    def close(self) -> None:
        if not self.enabled:
            return
        self.stream.write(("\r" if self._tty else "") + self.line() + "\n")
        self.stream.flush()
        self.enabled = False
