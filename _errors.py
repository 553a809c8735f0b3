"""The error type seatfit raises for every user mistake.

A :class:`SeatfitError` renders as one line: where the problem is, what is wrong and
how to fix it. The CLI prints that line and exits with status 2; it never shows a
traceback for one of these.
"""

from __future__ import annotations


class SeatfitError(Exception):
    """A problem with the user's input (file, option, value), described in one line.

    Parameters
    ----------
    what:
        What is wrong, e.g. ``"frequency 3.0 Hz appears twice"``.
    where:
        Where it is, e.g. ``"data.csv, row 7, column 'frequency_hz'"``.
    fix:
        How to fix it, e.g. ``"remove or average the duplicate rows"``.
    """

    def __init__(self, what: str, *, where: str | None = None, fix: str | None = None):
        self.what = what
        self.where = where
        self.fix = fix
        super().__init__(self.line())

    def line(self) -> str:
        """The one-line message: ``WHERE: WHAT; FIX``."""
        text = self.what if self.where is None else f"{self.where}: {self.what}"
        if self.fix:
            text = f"{text}; {self.fix}"
        return " ".join(text.split())


class SeatfitWarning(UserWarning):
    """Input that is valid but probably not what was meant, in one line like an error's.
    The CLI prints it as ``seatfit: warning: <line>``, once per distinct message."""


class ModelError(SeatfitError):
    """A model file, model name or parameter is wrong."""


class DatasetError(SeatfitError):
    """A data file or dataset is wrong."""


class FitError(SeatfitError):
    """A fit cannot be set up or did not produce a usable result."""
