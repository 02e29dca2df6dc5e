"""MSB-first bit writer and reader for FBA bitstreams (spec 5.1, bit accounting decision 6).

Why a module of its own: the predictive coder (codec.bitstream), the arithmetic coder (codec.arith) and the
DCT coder (codec.dct.stream) all share one notion of bit position, of start-code stuffing and of "ran off the end".
The reader never raises IndexError: every read past the end raises ``BitstreamError`` naming the bit offset
and the field being read, so hostile input always yields a precise, catchable error.

Speed: the writer batches bits in an int accumulator and spills whole bytes; the reader slices at most a few
bytes per read. The arithmetic coder uses its own tight loops but goes through these positions.
"""

from __future__ import annotations

from codec.errors import BitstreamError

START_CODE_PREFIX = 0x000001
FBA_OBJECT_START_CODE = 0x000001BA
FBA_OBJECT_PLANE_START_CODE = 0x000001BB
VISUAL_OBJECT_SEQUENCE_END_CODE = 0x000001B1


def stuffing_bits(bit_length: int) -> tuple[int, int]:
    """Decision 6 / spec 5.1 next_start_code(): a '0' then '1's up to the byte boundary; 0x7F when aligned.

    Returns (value, nbits) of the stuffing to write after ``bit_length`` bits. The single place of this rule.
    """
    n = 8 - (bit_length & 7)  # 1..8; 8 when already aligned
    return (1 << (n - 1)) - 1, n


class BitWriter:
    """Collects bits MSB first into bytes."""

    __slots__ = ("_buf", "_acc", "_nacc")

    def __init__(self) -> None:
        self._buf = bytearray()
        self._acc = 0  # pending bits, fewer than 8 after each call
        self._nacc = 0

    def write(self, value: int, nbits: int) -> None:
        """Append the low ``nbits`` bits of ``value`` (must be 0 <= value < 2**nbits), MSB first."""
        if nbits <= 0:
            if nbits == 0:
                return
            raise ValueError(f"negative bit count {nbits}")
        if value < 0 or value >> nbits:
            raise ValueError(f"value {value} does not fit in {nbits} bits")
        acc = (self._acc << nbits) | value
        n = self._nacc + nbits
        if n >= 8:
            rem = n & 7
            nbytes = n >> 3
            self._buf += (acc >> rem).to_bytes(nbytes, "big")
            acc &= (1 << rem) - 1
            n = rem
        self._acc = acc
        self._nacc = n

    def write_bit(self, b: int) -> None:
        """Append one bit (any truthy value is a 1)."""
        acc = (self._acc << 1) | (1 if b else 0)
        n = self._nacc + 1
        if n == 8:
            self._buf.append(acc)
            acc = 0
            n = 0
        self._acc = acc
        self._nacc = n

    def write_bits_str(self, bits: str) -> None:
        """Append bits given as a '0'/'1' string (spaces ignored): handy for hand-built test streams."""
        s = bits.replace(" ", "").replace("_", "")
        if s:
            self.write(int(s, 2), len(s))

    def next_start_code(self) -> None:
        """Write next_start_code() stuffing (decision 6)."""
        value, n = stuffing_bits(self.bit_length)
        self.write(value, n)

    def start_code(self, code: int) -> None:
        """Write stuffing then the 32-bit start code ``code`` (e.g. FBA_OBJECT_START_CODE)."""
        if code >> 8 != START_CODE_PREFIX:
            raise ValueError(f"0x{code:08X} is not a start code")
        self.next_start_code()
        self.write(code, 32)

    def align_zero(self) -> None:
        """Pad with '0' bits to the byte boundary (not stuffing; used only where a format asks for it)."""
        if self._nacc:
            self.write(0, 8 - self._nacc)

    @property
    def bit_length(self) -> int:
        """Number of bits written so far."""
        return (len(self._buf) << 3) + self._nacc

    def getvalue(self) -> bytes:
        """The bytes written so far; a partial last byte is padded with '0' bits (callers normally align first)."""
        if self._nacc:
            return bytes(self._buf) + bytes([(self._acc << (8 - self._nacc)) & 0xFF])
        return bytes(self._buf)

    def bits(self) -> str:
        """The bits written so far as a '0'/'1' string (for tests and debugging)."""
        n = self.bit_length
        if n == 0:
            return ""
        return format(int.from_bytes(self.getvalue(), "big") >> ((-n) & 7), f"0{n}b")


_BIT_TABLE = bytes.maketrans(b"01", b"\x00\x01")


class BitReader:
    """Reads bits MSB first; ``pos`` is the bit position and may be set (the arithmetic decoder re-aligns)."""

    __slots__ = ("data", "nbits", "_pos", "frame", "_padded", "_bits")

    #: Zero bytes after the data in ``padded``: how far the arithmetic decoder's look-ahead may run past the end.
    PADDING = 16

    def __init__(self, data: bytes, *, frame: int | None = None) -> None:
        self.data = bytes(data)
        self.nbits = len(self.data) << 3
        self._pos = 0
        self.frame = frame  # the frame being decoded, for error messages; callers update it
        self._padded: bytes | None = None
        self._bits: bytes | None = None

    @property
    def padded(self) -> bytes:
        """The data followed by PADDING zero bytes (built once), for loops that read ahead without bounds checks."""
        if self._padded is None:
            self._padded = self.data + bytes(self.PADDING)
        return self._padded

    @property
    def bit_array(self) -> bytes:
        """``padded`` as one byte (0 or 1) per bit, built once: the arithmetic decoder indexes it per bit."""
        if self._bits is None:
            p = self.padded
            self._bits = format(int.from_bytes(p, "big"), f"0{len(p) * 8}b").encode().translate(_BIT_TABLE)
        return self._bits

    # -- position ---------------------------------------------------------------------------------------
    @property
    def pos(self) -> int:
        return self._pos

    @pos.setter
    def pos(self, value: int) -> None:
        if value < 0 or value > self.nbits:
            raise BitstreamError(f"bit position {value} outside the stream of {self.nbits} bits",
                                 bit=self._pos, frame=self.frame)
        self._pos = value

    @property
    def bits_left(self) -> int:
        return self.nbits - self._pos

    def byte_aligned(self) -> bool:
        return not (self._pos & 7)

    def error(self, message: str, field: str | None = None, bit: int | None = None) -> BitstreamError:
        """A BitstreamError at the current (or given) position and frame."""
        return BitstreamError(message, bit=self._pos if bit is None else bit, frame=self.frame, field=field)

    # -- reading ----------------------------------------------------------------------------------------
    def read(self, nbits: int, field: str | None = None) -> int:
        """Read ``nbits`` bits as an unsigned int; BitstreamError past the end."""
        pos = self._pos
        end = pos + nbits
        if end > self.nbits or nbits < 0:
            raise BitstreamError(f"unexpected end of stream: {nbits} bits wanted, {self.nbits - pos} left",
                                 bit=pos, frame=self.frame, field=field)
        if nbits == 0:
            return 0
        b0 = pos >> 3
        b1 = (end + 7) >> 3
        self._pos = end
        return (int.from_bytes(self.data[b0:b1], "big") >> ((b1 << 3) - end)) & ((1 << nbits) - 1)

    def read_bit(self, field: str | None = None) -> int:
        """Read one bit."""
        pos = self._pos
        if pos >= self.nbits:
            raise BitstreamError("unexpected end of stream: 1 bit wanted, 0 left", bit=pos, frame=self.frame,
                                 field=field)
        self._pos = pos + 1
        return (self.data[pos >> 3] >> (7 - (pos & 7))) & 1

    def peek(self, nbits: int) -> int | None:
        """The next ``nbits`` bits without consuming them, or None when fewer remain."""
        if self._pos + nbits > self.nbits:
            return None
        save = self._pos
        value = self.read(nbits)
        self._pos = save
        return value

    def skip(self, nbits: int, field: str | None = None) -> None:
        if self._pos + nbits > self.nbits:
            raise BitstreamError(f"unexpected end of stream: {nbits} bits to skip, {self.bits_left} left",
                                 bit=self._pos, frame=self.frame, field=field)
        self._pos += nbits

    # -- start codes --------------------------------------------------------------------------------------
    def _stuffing_len_here(self) -> int | None:
        """Length of valid next_start_code() stuffing at pos, or None if the bits there are not stuffing."""
        value, n = stuffing_bits(self._pos)
        got = self.peek(n)
        return n if got == value else None

    def nextbits_bytealigned(self, n: int) -> int | None:
        """The ``n`` bits from the next byte-aligned position, looking past stuffing (spec nextbits_bytealigned()).

        When pos is aligned and the next byte is 0x7F (stuffing), the bits after it are returned; when not
        aligned, the bits from the next byte boundary. None when fewer than ``n`` bits remain there.
        """
        pos = self._pos
        if pos & 7:
            start = (pos + 7) & ~7
        elif self.peek(8) == 0x7F:
            start = pos + 8
        else:
            start = pos
        if start + n > self.nbits:
            return None
        save = self._pos
        self._pos = start
        value = self.read(n)
        self._pos = save
        return value

    def start_code_next(self) -> int | None:
        """The start code that follows valid stuffing at pos (or a bare aligned one), else None. Consumes nothing."""
        n = self._stuffing_len_here()
        if n is not None and self._pos + n + 32 <= self.nbits:
            code = self.nextbits_at(self._pos + n, 32)
            if code >> 8 == START_CODE_PREFIX:
                return code
        if not (self._pos & 7):
            code = self.peek(32)
            if code is not None and code >> 8 == START_CODE_PREFIX:
                return code
        return None

    def nextbits_at(self, bit: int, n: int) -> int | None:
        """The ``n`` bits at absolute bit offset ``bit`` (None beyond the end); consumes nothing."""
        if bit < 0 or bit + n > self.nbits:
            return None
        save = self._pos
        self._pos = bit
        value = self.read(n)
        self._pos = save
        return value

    def next_start_code(self, *, lenient: bool = False, field: str = "next_start_code") -> bool:
        """Consume next_start_code() stuffing (decision 6). Returns True if stuffing was read.

        Strict: the stuffing must be present and well formed, else BitstreamError. Lenient: an aligned position
        with no stuffing is accepted and False returned, so the caller can report it (never silently).
        """
        n = self._stuffing_len_here()
        if n is not None:
            self._pos += n
            return True
        if lenient and not (self._pos & 7):
            return False
        raise self.error("malformed next_start_code() stuffing (expected '0' then '1's to the byte boundary)",
                         field=field)

    def read_start_code(self, expected: int | None = None, *, lenient: bool = False,
                        field: str = "start_code") -> int:
        """Consume stuffing and a 32-bit start code; check it equals ``expected`` when given."""
        at = self._pos
        self.next_start_code(lenient=lenient, field=field)
        code = self.read(32, field)
        if code >> 8 != START_CODE_PREFIX or (expected is not None and code != expected):
            want = f"0x{expected:08X}" if expected is not None else "a start code"
            raise BitstreamError(f"expected {want}, found 0x{code:08X}", bit=at, frame=self.frame, field=field)
        return code

    def find_start_code(self, code: int | None = None, from_bit: int | None = None) -> int | None:
        """Bit offset of the next byte-aligned start code (``code`` if given) at or after ``from_bit``; None if none.

        Used for resynchronisation: scans bytes, so it is linear in the stream length.
        """
        start = ((self._pos if from_bit is None else from_bit) + 7) >> 3
        data = self.data
        prefix = b"\x00\x00\x01" if code is None else code.to_bytes(4, "big")
        i = data.find(prefix, start)
        while i >= 0:
            if i + 4 <= len(data):
                return i << 3
            i = data.find(prefix, i + 1)
        return None
