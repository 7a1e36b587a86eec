"""`.npy` and `.npz` bodies without copying the numbers (docs/batch.md, "without copying").

A request body is a list of parts: the small headers this module writes, and each array's own
memory as a `memoryview`, sent as it is. An `.npy` answer is read from the socket straight into
the array it becomes (`NpyReader`); an `.npz` answer (several arrays) is parsed by NumPy.
"""

from __future__ import annotations

import ast
import io
import struct
import zlib
from typing import Any

import numpy as np
import numpy.typing as npt

Parts = list["bytes | memoryview"]


def _npy_header(a: npt.NDArray[Any]) -> bytes:
    head = io.BytesIO()
    np.lib.format.write_array_header_1_0(head, np.lib.format.header_data_from_array_1_0(a))
    return head.getvalue()


def npy_parts(a: npt.NDArray[Any]) -> Parts:
    """np.save's bytes of a C-contiguous array: its header, then a view of its memory."""
    return [_npy_header(a), a.data.cast("B")]


def npz_parts(arrays: dict[str, npt.NDArray[Any]]) -> Parts:
    """np.savez's bytes (a zip of stored `.npy` members named by field), the arrays not copied.

    The zip is written by hand because `zipfile` copies every byte it writes; only the CRC-32
    has to read the numbers. Bodies are far below 4 GiB (the server's limit is 64 MiB), so no
    zip64 records are needed.
    """
    parts: Parts = []
    central: list[bytes] = []
    offset = 0
    for name, a in arrays.items():
        fname = f"{name}.npy".encode()
        head = _npy_header(a)
        data = a.data.cast("B")
        crc = zlib.crc32(data, zlib.crc32(head))
        size = len(head) + len(data)
        # local file header: version 2.0, no flags, stored, no time, crc, sizes, name
        local = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 0, 0, 0x21, crc, size, size,
                            len(fname), 0) + fname
        central.append(struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 0, 0, 0x21,
                                   crc, size, size, len(fname), 0, 0, 0, 0, 0, offset) + fname)
        parts += [local, head, data]
        offset += len(local) + size
    cd = b"".join(central)
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(central), len(central), len(cd),
                      offset, 0)
    parts += [cd, end]
    return parts


class NpyReader:
    """Reads an `.npy` body fed in chunks into one preallocated array (no intermediate copy)."""

    def __init__(self) -> None:
        self._head = bytearray()
        self._array: npt.NDArray[Any] | None = None
        self._view: memoryview | None = None
        self._filled = 0

    def feed(self, chunk: bytes) -> None:
        if self._view is None:
            self._head += chunk
            if not self._parse_header():
                return
            return
        self._put(chunk)

    def _parse_header(self) -> bool:
        h = self._head
        if len(h) < 10:
            return False
        if bytes(h[:6]) != b"\x93NUMPY":
            raise ValueError("the answer is not an .npy file")
        major = h[6]
        if major == 1:
            n, start = struct.unpack("<H", h[8:10])[0], 10
        else:
            if len(h) < 12:
                return False
            n, start = struct.unpack("<I", h[8:12])[0], 12
        if len(h) < start + n:
            return False
        header = ast.literal_eval(bytes(h[start:start + n]).decode("latin1"))
        if header["fortran_order"]:
            raise ValueError("a Fortran-order .npy answer")
        self._array = np.empty(header["shape"], dtype=np.dtype(header["descr"]))
        self._view = self._array.data.cast("B") if self._array.size else memoryview(b"")
        rest = bytes(h[start + n:])
        self._head = bytearray()
        if rest:
            self._put(rest)
        return True

    def _put(self, chunk: bytes) -> None:
        assert self._view is not None
        end = self._filled + len(chunk)
        if end > len(self._view):
            raise ValueError("trailing bytes after the .npy array")
        self._view[self._filled:end] = chunk
        self._filled = end

    def result(self) -> npt.NDArray[Any]:
        if self._array is None or self._view is None or self._filled != len(self._view):
            raise ValueError("a truncated .npy answer")
        return self._array


def read_npz(body: bytes) -> dict[str, npt.NDArray[Any]]:
    """Every array of an `.npz` answer, by field name."""
    with np.load(io.BytesIO(body), allow_pickle=False) as z:
        return {name: z[name] for name in z.files}
