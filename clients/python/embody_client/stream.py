"""Byte and bit streams for the binary codecs, in the style of yojimbo's serialize (as
proto/src/stream.h in C++): one serialize function per layout serves writing, reading and
measuring.

Every field call takes the value to write and returns the value of the field: a writer writes its
argument and returns it, a reader ignores it and returns what it read. A serialize function is
``x = s.u8(x)`` for each field in wire order, so encode and decode cannot disagree about the
layout. Little-endian; bits are packed least-significant first.
"""

from __future__ import annotations

import struct



class Writer:
    """Appends to a bytearray; struct refuses values that do not fit their field."""

    reading = False

    def __init__(self) -> None:
        self.out = bytearray()
        self._acc = 0
        self._bit = 0

    def _put(self, fmt: str, v):
        self.out += struct.pack(fmt, v)
        return v

    def u8(self, v): return self._put("<B", v)
    def u16(self, v): return self._put("<H", v)
    def u32(self, v): return self._put("<I", v)
    def i16(self, v): return self._put("<h", v)
    def f32(self, v): return self._put("<f", v)
    def f64(self, v): return self._put("<d", v)

    def bits(self, v: int, count: int) -> int:
        self._acc |= (v & ((1 << count) - 1)) << self._bit
        self._bit += count
        while self._bit >= 8:
            self.out.append(self._acc & 0xFF)
            self._acc >>= 8
            self._bit -= 8
        return v

    def align(self) -> None:
        if self._bit:
            self.out.append(self._acc)
            self._acc = 0
            self._bit = 0


class Measurer:
    """Counts the bytes a Writer would write."""

    reading = False

    def __init__(self) -> None:
        self._bits = 0

    @property
    def size(self) -> int:
        return (self._bits + 7) // 8

    def _add(self, n: int, v):
        self._bits += n
        return v

    def u8(self, v): return self._add(8, v)
    def u16(self, v): return self._add(16, v)
    def u32(self, v): return self._add(32, v)
    def i16(self, v): return self._add(16, v)
    def f32(self, v): return self._add(32, v)
    def f64(self, v): return self._add(64, v)
    def bits(self, v, count: int): return self._add(count, v)

    def align(self) -> None:
        self._bits = (self._bits + 7) // 8 * 8


class Reader:
    """Never reads past the end: the first error is kept (``error``) and later reads return 0."""

    reading = True

    def __init__(self, data: bytes, offset: int = 0) -> None:
        self._data = data
        self.pos = offset
        self._current = 0
        self._bit = 0
        self.error: str | None = None

    @property
    def remaining(self) -> int:
        return len(self._data) - self.pos

    def fail(self, error: str) -> None:
        if self.error is None:
            self.error = error

    def _get(self, fmt: str):
        n = struct.calcsize(fmt)
        if self.error is not None:
            return 0
        if self.pos + n > len(self._data):
            self.fail("truncated")
            return 0
        (v,) = struct.unpack_from(fmt, self._data, self.pos)
        self.pos += n
        return v

    def u8(self, _v=0): return self._get("<B")
    def u16(self, _v=0): return self._get("<H")
    def u32(self, _v=0): return self._get("<I")
    def i16(self, _v=0): return self._get("<h")
    def f32(self, _v=0): return self._get("<f")
    def f64(self, _v=0): return self._get("<d")

    def bits(self, _v, count: int) -> int:
        value = got = 0
        while got < count:
            if self._bit == 0:
                self._current = self.u8()
            n = min(count - got, 8 - self._bit)
            value |= ((self._current >> self._bit) & ((1 << n) - 1)) << got
            got += n
            self._bit = (self._bit + n) & 7
        return value

    def align(self) -> None:
        if self._bit:
            if self._current >> self._bit:
                self.fail("out_of_range")
            self._bit = 0
