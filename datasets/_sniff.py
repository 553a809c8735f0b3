"""Recognising what a file really is from its first bytes, whatever its extension says."""

from __future__ import annotations

MATLAB = "a MATLAB .mat file"
BINARY = "binary data (it contains NUL bytes)"

_MAGIC = (
    (b"PK\x03\x04", "a ZIP archive (an Excel .xlsx or other office file?)"),
    (b"\xd0\xcf\x11\xe0", "an old Office file (Excel .xls?)"),
    (b"MATLAB 7.3", "a MATLAB v7.3 (HDF5) .mat file"),
    (b"MATLAB", MATLAB),
    (b"\x89HDF", "an HDF5 file"),
    (b"%PDF", "a PDF document"),
    (b"\x89PNG", "a PNG image"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"GIF8", "a GIF image"),
    (b"\x1f\x8b", "a gzip archive"),
    (b"\xff\xfe", "UTF-16 text"),
    (b"\xfe\xff", "UTF-16 text"),
)


def binary_kind(data: bytes) -> str | None:
    """What ``data`` is if it is not plain text (``"a PDF document"``...), else ``None``."""
    for magic, kind in _MAGIC:
        if data.startswith(magic):
            return kind
    if b"\0" in data[:65536]:
        return BINARY
    return None
