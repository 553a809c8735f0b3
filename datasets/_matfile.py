"""A strict reader for MATLAB 5-format ``.mat`` files (MATLAB's -v6 and -v7 saves).

scipy.io.loadmat can crash the interpreter (a segmentation fault) on a damaged file,
which no ``try`` can catch, so files are parsed here instead: every length is checked
against the bytes actually present before anything is read, and any inconsistency is
a :class:`DatasetError`. Only what a dataset needs is supported: numeric arrays (real
or complex, any MATLAB storage type) and char arrays; other classes (struct, cell,
sparse, object) are reported by class name. Layout: MATLAB "MAT-File Format"
(a 128-byte header, then tagged data elements, compressed with zlib or not).
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

import numpy as np

from seatfit._errors import DatasetError

_HEADER = 128
#: Decompressed size limit per variable, bytes: far above any frequency-response
#: dataset, low enough that a damaged (or hostile) file cannot exhaust memory.
MAX_ELEMENT_BYTES = 64 * 2**20

_MI_MATRIX, _MI_COMPRESSED = 14, 15
_NUMERIC_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 9: "f8", 12: "i8"}
_NUMERIC_TYPES[13] = "u8"
_CHAR_CLASS = 4
_CLASS_NAMES = {1: "cell", 2: "struct", 3: "object", 5: "sparse", 16: "function handle"}
_CLASS_NAMES |= {17: "opaque"}
_NUMERIC_CLASSES = range(6, 16)  # double, single, int8 ... uint64


@dataclass(frozen=True)
class Unsupported:
    """A variable of a MATLAB class a dataset cannot hold (struct, cell...)."""

    class_name: str


class _Bad(Exception):
    """Internal: the bytes are inconsistent (turned into a DatasetError by the caller)."""


def read_variables(data: bytes, where: str) -> dict[str, np.ndarray | str | Unsupported]:
    """The variables of a MATLAB 5 ``.mat`` file: numeric arrays with MATLAB's shape
    (complex if stored so), strings for char arrays, :class:`Unsupported` otherwise."""
    try:
        return _read(data)
    except _Bad as exc:
        raise DatasetError(
            f"damaged or unsupported MATLAB .mat file ({exc})",
            where=where,
            fix="save it again from MATLAB with save(..., '-v7')",
        ) from None


def _read(data: bytes) -> dict:
    if len(data) < _HEADER:
        raise _Bad("shorter than the 128-byte header")
    marker = data[126:128]
    if marker not in (b"IM", b"MI"):
        raise _Bad("no endian marker in the header")
    order = "<" if marker == b"IM" else ">"
    out, pos = {}, _HEADER
    while pos < len(data):
        kind, size, start, end = _tag(data, pos, order)
        if kind == _MI_COMPRESSED:
            element = _inflate(data[start:end])
            inner_kind, inner_size, inner_start, inner_end = _tag(element, 0, order)
            if inner_kind != _MI_MATRIX:
                raise _Bad(f"compressed element of type {inner_kind}, not a matrix")
            name, value = _matrix(element[inner_start:inner_end], order)
            pos = end
        elif kind == _MI_MATRIX:
            name, value = _matrix(data[start:end], order)
            pos = start + _padded(size)
        else:
            raise _Bad(f"top-level element of type {kind}")
        if name in out:
            raise _Bad(f"variable '{name}' appears twice")
        out[name] = value
    return out


def _padded(size: int) -> int:
    return (size + 7) // 8 * 8


def _tag(data: bytes, pos: int, order: str) -> tuple[int, int, int, int]:
    """``(type, size, data start, data end)`` of the element at ``pos``."""
    if pos + 8 > len(data):
        raise _Bad("an element header is cut off")
    word, size = struct.unpack_from(order + "II", data, pos)
    if word >> 16:  # small element: size and type packed in one word, data in 4 bytes
        kind, size = word & 0xFFFF, word >> 16
        if size > 4:
            raise _Bad(f"a small element claims {size} bytes")
        return kind, size, pos + 4, pos + 4 + size
    end = pos + 8 + size
    if end > len(data):
        raise _Bad(f"an element claims {size} bytes, {len(data) - pos - 8} remain")
    return word, size, pos + 8, end


def _inflate(compressed: bytes) -> bytes:
    inflater = zlib.decompressobj()
    try:
        element = inflater.decompress(compressed, MAX_ELEMENT_BYTES)
    except zlib.error as exc:
        raise _Bad(f"compressed data is damaged: {exc}") from None
    if inflater.unconsumed_tail:
        raise _Bad(f"a variable decompresses to more than {MAX_ELEMENT_BYTES} bytes")
    return element


def _elements(data: bytes, order: str) -> list[tuple[int, bytes]]:
    """The sub-elements of a matrix element, as (type, data bytes)."""
    out, pos = [], 0
    while pos < len(data):
        kind, size, start, end = _tag(data, pos, order)
        out.append((kind, data[start:end]))
        pos = pos + 8 if start == pos + 4 else start + _padded(size)
    return out


def _matrix(data: bytes, order: str) -> tuple[str, np.ndarray | str | Unsupported]:
    parts = _elements(data, order)
    if len(parts) < 3:
        raise _Bad("matrix element without flags, dimensions and name")
    (flags_type, flags), (dims_type, dims_bytes), (name_type, name_bytes) = parts[:3]
    if flags_type != 6 or len(flags) != 8 or dims_type != 5 or len(dims_bytes) % 4:
        raise _Bad("matrix flags or dimensions malformed")
    if name_type not in (1, 2):
        raise _Bad("matrix name malformed")
    try:
        name = name_bytes.decode("ascii")
    except UnicodeDecodeError:
        raise _Bad("variable name is not ASCII") from None
    word = struct.unpack_from(order + "I", flags)[0]
    class_id, is_complex = word & 0xFF, bool(word & 0x800)
    shape = struct.unpack(order + f"{len(dims_bytes) // 4}i", dims_bytes)
    if len(shape) < 2 or min(shape) < 0:
        raise _Bad(f"variable '{name}' has dimensions {shape}")
    if class_id not in _NUMERIC_CLASSES and class_id != _CHAR_CLASS:
        return name, Unsupported(_CLASS_NAMES.get(class_id, f"class {class_id}"))
    count = int(np.prod(shape, dtype=np.int64))
    needed = 4 + int(is_complex)
    if len(parts) != needed:
        raise _Bad(f"variable '{name}' has {len(parts)} parts, expected {needed}")
    real = _values(*parts[3], count, order, name)
    if class_id == _CHAR_CLASS:
        return name, _text(real, parts[3][0], shape, name)
    if is_complex:
        real = real + 1j * _values(*parts[4], count, order, name)
    return name, real.reshape(shape, order="F")


def _values(kind: int, data: bytes, count: int, order: str, name: str) -> np.ndarray:
    code = _NUMERIC_TYPES.get(kind) or {16: "u1", 17: "u2", 18: "u4"}.get(kind)
    if code is None:
        raise _Bad(f"variable '{name}' stores values as type {kind}")
    dtype = np.dtype(order + code)
    if len(data) != count * dtype.itemsize and kind != 16:
        raise _Bad(f"variable '{name}' has {len(data)} bytes for {count} values")
    return np.frombuffer(data, dtype=dtype).astype(np.float64 if kind < 16 else np.int64)


def _text(codes: np.ndarray, kind: int, shape: tuple[int, ...], name: str) -> str:
    if kind == 16:  # UTF-8: the byte count is not the character count
        raw = codes.astype(np.uint8).tobytes()
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise _Bad(f"char variable '{name}' is not valid UTF-8") from None
    try:
        chars = [chr(int(c)) for c in codes]
    except (ValueError, OverflowError):
        raise _Bad(f"char variable '{name}' holds invalid characters") from None
    rows = np.array(chars, dtype=object).reshape(shape[0], -1, order="F") if chars else []
    return "".join("".join(row) for row in rows)
