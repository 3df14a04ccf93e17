"""Progress of long CLI work: a live bar on a terminal (rich), one plain line every
``every`` seconds otherwise (a log file or CI gets lines, not ``\\r`` frames)."""

from __future__ import annotations

import sys
import time


class Reporter:
    """``update(done, text)`` as work goes on, ``close()`` at the end (prints the last state)."""

    def __init__(self, total: int, label: str, every: float = 10.0, stream=None):
        self.total, self.label, self.every = total, label, every
        self.stream = stream or sys.stderr
        self.bar = None
        self.last_line = -float("inf")
        self.done, self.text = 0, ""
        if self.stream.isatty():
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TimeRemainingColumn(), TextColumn("{task.fields[text]}"),
                console=Console(file=self.stream), transient=False,
            )  # fmt: skip
            self.task = self.bar.add_task(label, total=total, text="")
            self.bar.start()

    def update(self, done: int, text: str = "") -> None:
        self.done, self.text = done, text
        if self.bar is not None:
            self.bar.update(self.task, completed=done, text=text)
        elif time.monotonic() - self.last_line >= self.every:
            self._line()

    def _line(self) -> None:
        self.last_line = time.monotonic()
        print(f"{self.label}: {self.done}/{self.total} {self.text}", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
        else:
            self._line()
