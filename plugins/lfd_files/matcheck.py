"""A structural check of one MATLAB v5 variable, before ``scipy.io.loadmat`` reads it.

scipy's v5 reader is not hardened against untrusted files (its ``loadmat`` docstring says so
since scipy 1.17): a data element whose type code is not a MATLAB type (0, 8, 10, 11, 14, 15,
19 and up) makes it index a C array out of bounds, and the process dies with a segmentation
fault (seen here on bit-flipped copies of a valid file; scipy/scipy#25349 describes the cause).
Nesting deep enough exhausts its C stack the same way.

:func:`check_variable` walks the variable's elements in the order scipy 1.17 reads them (array flags,
dimensions, name, then per class: numeric data, characters, sparse indices, cells, struct
fields, object class names, function handles; an opaque object's name, type system, class
and matrix) and raises :class:`ValueError` for any type code, size, dimension, nesting depth or
framing that scipy would not read cleanly. Only the structure is read; no array is built.
"""

from __future__ import annotations

import struct

_MI_INT8, _MI_INT32, _MI_UINT32, _MI_MATRIX, _MI_UTF8 = 1, 5, 6, 14, 16
DATA_TYPES = frozenset({1, 2, 3, 4, 5, 6, 7, 9, 12, 13, 16, 17, 18})  # the codes scipy has a dtype for
_CELL, _STRUCT, _OBJECT, _CHAR, _SPARSE, _FUNCTION, _OPAQUE = 1, 2, 3, 4, 5, 16, 17
_NUMERIC = frozenset(range(6, 16))  # double, single, int8 ... uint64
_COMPLEX = 0x800
MAX_DEPTH = 32  # matrices within matrices; the baxter_valve file nests 4 deep


class _Walk:
    """The elements of one variable's bytes (little- or big-endian), read in scipy's order."""

    def __init__(self, buf: bytes, endian: str) -> None:
        self.buf, self.endian, self.at = buf, endian, 0

    def _tag(self, end: int) -> tuple[int, int, int]:
        """``(mdtype, nbytes, data offset)`` of the element at ``at``; moves ``at`` past it (padding included)."""
        if self.at + 8 > end:
            raise ValueError(f"an element tag at byte {self.at} runs past the end of its matrix ({end})")
        (word,) = struct.unpack_from(self.endian + "I", self.buf, self.at)
        if word >> 16:  # small element: type and size in one word, up to 4 bytes of data in the next
            mdtype, nbytes, data = word & 0xFFFF, word >> 16, self.at + 4
            if nbytes > 4:
                raise ValueError(f"a small element at byte {self.at} declares {nbytes} bytes (at most 4)")
            self.at += 8
            return mdtype, nbytes, data
        mdtype, nbytes = struct.unpack_from(self.endian + "II", self.buf, self.at)
        data = self.at + 8
        if data + nbytes > end:
            raise ValueError(f"an element at byte {self.at} declares {nbytes} bytes, past the end of its matrix")
        self.at = data + nbytes + (-nbytes % 8)
        return mdtype, nbytes, data

    def data(self, end: int, what: str) -> int:
        """A numeric or character element; returns its byte count."""
        at = self.at
        mdtype, nbytes, _ = self._tag(end)
        if mdtype not in DATA_TYPES:
            raise ValueError(f"{what} at byte {at} has data type {mdtype}, which is not a MATLAB data type")
        return nbytes

    def ints(self, end: int, what: str) -> tuple[int, ...]:
        at = self.at
        mdtype, nbytes, data = self._tag(end)
        if mdtype not in (_MI_INT32, _MI_UINT32) or nbytes % 4:
            raise ValueError(f"{what} at byte {at} is not a list of 32-bit integers (type {mdtype}, {nbytes} bytes)")
        return struct.unpack_from(self.endian + ("i" if mdtype == _MI_INT32 else "I") * (nbytes // 4), self.buf, data)

    def text(self, end: int, what: str) -> bytes:
        at = self.at
        mdtype, nbytes, data = self._tag(end)
        if mdtype not in (_MI_INT8, _MI_UTF8):
            raise ValueError(f"{what} at byte {at} is not text (type {mdtype})")
        return self.buf[data : data + nbytes]

    def matrix(self, end: int, depth: int) -> None:
        """One miMATRIX element and everything in it, which must fill it exactly."""
        if depth > MAX_DEPTH:
            raise ValueError(f"matrices nest more than {MAX_DEPTH} deep (at byte {self.at})")
        at = self.at
        mdtype, nbytes, data = self._tag(end)
        if mdtype != _MI_MATRIX:
            raise ValueError(f"the element at byte {at} has type {mdtype}, expected a matrix (14)")
        if nbytes == 0:
            return  # an empty matrix: scipy reads nothing more
        inner, self.at = data + nbytes, data
        flags = self.ints(inner, "the array flags")  # scipy reads this element as 16 bytes, whatever its tag says
        if len(flags) != 2 or self.at != data + 16:
            raise ValueError(f"the array flags at byte {data} are not 2 numbers in a 16-byte element")
        mclass, is_complex = flags[0] & 0xFF, bool(flags[0] & _COMPLEX)
        if mclass == _OPAQUE:  # no dimensions: a name, a type system ("MCOS"), a class, then the object's matrix
            for what in ("the array name", "the opaque object's type system", "its class name"):
                self.text(inner, what)
            self.matrix(inner, depth + 1)
        else:
            self._content(inner, mclass, is_complex, at, depth)
        if self.at != inner:
            raise ValueError(f"the matrix at byte {at} declares {nbytes} bytes but holds {self.at - data}")

    def _content(self, inner: int, mclass: int, is_complex: bool, at: int, depth: int) -> None:
        """Dimensions, name and the data of a matrix of any class but opaque, in scipy's order."""
        dims = self.ints(inner, "the dimensions")
        if not 2 <= len(dims) <= 32 or any(d < 0 or d >= 2**31 for d in dims):
            raise ValueError(f"the matrix at byte {at} has dimensions {list(dims)}")
        self.text(inner, "the array name")
        count = 1
        for d in dims:
            count *= d
        if mclass in _NUMERIC:
            for part in ("real", "imaginary")[: 1 + is_complex]:
                self.data(inner, f"the {part} part")
        elif mclass == _CHAR:
            self.data(inner, "the characters")
        elif mclass == _SPARSE:
            for part in ("row indices", "column pointers", "real part", "imaginary part")[: 3 + is_complex]:
                self.data(inner, f"the sparse {part}")
        elif mclass == _CELL:
            self._children(inner, count, depth)
        elif mclass in (_STRUCT, _OBJECT):
            if mclass == _OBJECT:
                self.text(inner, "the class name")
            (length,) = self.ints(inner, "the field name length")[:1] or (0,)
            names = self.text(inner, "the field names")
            if length <= 0 or len(names) % length:
                raise ValueError(f"the struct at byte {at} has {len(names)} bytes of field names of length {length}")
            self._children(inner, count * (len(names) // length), depth)
        elif mclass == _FUNCTION:
            self.matrix(inner, depth + 1)
        else:
            raise ValueError(f"the matrix at byte {at} has class {mclass}, which is not a MATLAB class")

    def _children(self, end: int, count: int, depth: int) -> None:
        for _ in range(count):  # each child takes 8 bytes at least, so a forged count stops at the end
            self.matrix(end, depth + 1)


def check_variable(buf: bytes, endian: str) -> None:
    """Raise :class:`ValueError` unless ``buf`` (a variable's miMATRIX element, tag first) reads cleanly.

    Every matrix must be filled exactly by what its class reads (the files MATLAB and scipy write
    are), so that a reader going element by element sees the same elements as this walk.

    Parameters
    ----------
    buf : bytes
        The element as scipy reads it (inflated, for a compressed variable).
    endian : {"<", ">"}
        The file's byte order.
    """
    _Walk(buf, endian).matrix(len(buf), 0)
