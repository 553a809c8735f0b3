"""Atomic output: a file is either complete or absent, never half-written; the check of
an output folder or file before any work; and the one CSV text convention of every table
seatfit writes."""

from __future__ import annotations

import contextlib
import csv
import io
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from seatfit._errors import SeatfitError


def csv_text(header: Iterable[str], rows: Iterable[Iterable[str]]) -> str:
    """CSV text of ``header`` then ``rows`` of cells already formatted as text: RFC 4180
    quoting (a cell with a comma, a quote or a line break is quoted, quotes doubled),
    ``\\n`` line ends (the standard library's ``csv`` writer)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buffer.getvalue()


def output_folder(path: str | Path) -> Path:
    """``path`` as a folder to write into, checked before the work that fills it: a
    folder that exists, or one that can be made, whose nearest existing ancestor is a
    folder this process may write into. Otherwise a :class:`SeatfitError` naming the
    path, so that a mistyped ``--out`` (an existing file, say) fails in one line before
    a fit of minutes, not with a traceback after it. A check of permissions, not a
    promise: a write can still fail later (a full disk), and says so then."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise SeatfitError(
            "is a file, not a folder", where=str(path), fix="give a folder (it is made if missing)"
        )
    _check_writable(path, where=path, noun="this folder")
    return path


def output_file(path: str | Path) -> Path:
    """``path`` as a file to write, by the rule of :func:`output_folder`: not an existing
    folder, and its folder one that exists or can be made where this process may
    write. :func:`atomic_path` applies it, so every writer answers such a path in one
    line; commands call it before their work too."""
    path = Path(path)
    if path.is_dir():
        raise SeatfitError(
            "is a folder, not a file", where=str(path), fix="give the name of a file to write"
        )
    _check_writable(path.parent, where=path, noun="its folder")
    return path


def _check_writable(folder: Path, *, where: Path, noun: str) -> None:
    """The nearest existing ancestor of ``folder`` (itself included) must be a folder
    this process may write into; else a :class:`SeatfitError` at ``where``."""
    existing = next(p for p in (folder, *folder.parents, *folder.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise SeatfitError(
            f"cannot make {noun}: '{existing}' is a file",
            where=str(where),
            fix="give a path under an existing folder",
        )
    if not os.access(existing, os.W_OK | os.X_OK):
        raise SeatfitError(
            f"cannot write into '{existing}' (permission denied)",
            where=str(where),
            fix="give a path you may write into",
        )


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success.

    The temporary file keeps the suffix of ``path`` so that writers choosing a format
    from the extension (matplotlib's ``savefig``) still work. On an exception the
    temporary file is removed and ``path`` is left as it was. A path that cannot be a
    file to write (:func:`output_file`) is a :class:`SeatfitError` before anything is
    made.
    """
    path = output_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
