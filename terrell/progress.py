"""A minimal progress bar on stderr, shown only for work that takes longer than a second."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Progress over ``total`` steps; prints nothing until ``delay`` seconds have passed.

    Use as a context manager; call :meth:`advance` after each step.
    """

    def __init__(
        self, total: int, label: str = "", delay: float = 1.0, stream: TextIO | None = None
    ):
        self.total = max(1, int(total))
        self.label = label
        self.delay = delay
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self._start = time.monotonic()
        self._shown = False
        self._item = ""

    def __enter__(self) -> Progress:
        self._start = time.monotonic()
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if self._shown:
            if exc_type is None:
                self._draw(final=True)
                self.stream.write("\n")
            else:  # clear the bar: the error that follows is the only line left
                self.stream.write("\r" + " " * 80 + "\r")
            self.stream.flush()

    def step(self, item: str) -> None:
        """Announce the step now starting (shown beside the bar)."""
        self._item = item
        self._maybe_draw()

    def advance(self, n: int = 1) -> None:
        self.done = min(self.total, self.done + n)
        self._maybe_draw()

    def _maybe_draw(self) -> None:
        if not getattr(self.stream, "isatty", lambda: False)():
            return  # a log file or pipe gets no carriage-return animation
        if self._shown or time.monotonic() - self._start >= self.delay:
            self._shown = True
            self._draw()

    def _draw(self, final: bool = False) -> None:
        width = 24
        filled = int(width * self.done / self.total)
        elapsed = time.monotonic() - self._start
        item = "" if final else f" {self._item}"
        line = (
            f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] "
            f"{self.done}/{self.total} {elapsed:5.1f}s{item}"
        )
        self.stream.write(line[:120].ljust(80))
        self.stream.flush()
