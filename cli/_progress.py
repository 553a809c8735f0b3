"""A one-line progress bar on stderr, shown only when stderr is a terminal."""

from __future__ import annotations

import sys


class ProgressBar:
    """``bar(stage, done, total)`` redraws ``label stage [#####.....] done/total``."""

    def __init__(self, label: str, width: int = 30, stream=None):
        self.label = label
        self.width = width
        self.stream = stream or sys.stderr

    @property
    def active(self) -> bool:
        return self.stream.isatty()

    def __call__(self, stage: str, done: int, total: int) -> None:
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        end = "\n" if done >= total else ""
        self.stream.write(f"\r{self.label} {stage} [{bar}] {done}/{total}{end}")
        self.stream.flush()

    def or_none(self):
        """The bar if it would be seen, else ``None`` (no chunking, no drawing)."""
        return self if self.active else None
