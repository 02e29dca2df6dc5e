"""User-facing errors of the codec layer; each message names the place (file:line, byte/bit, frame, field)."""


class FbaError(Exception):
    """Base class: anything a user's input can cause. The CLI prints these without a traceback."""


class FapFileError(FbaError):
    """A malformed .fap text file."""

    def __init__(self, path: str, line: int | None, message: str) -> None:
        self.path, self.line, self.detail = path, line, message
        where = f"{path}:{line}" if line is not None else str(path)
        super().__init__(f"{where}: {message}")


class BitstreamError(FbaError):
    """A truncated, corrupt or hostile FBA bitstream."""

    def __init__(
        self, message: str, *, bit: int | None = None, frame: int | None = None, field: str | None = None
    ) -> None:
        self.bit, self.frame, self.field, self.detail = bit, frame, field, message
        parts = []
        if bit is not None:
            parts.append(f"byte {bit // 8} bit {bit % 8} (bit offset {bit})")
        if frame is not None:
            parts.append(f"frame {frame}")
        if field is not None:
            parts.append(f"field {field}")
        super().__init__((", ".join(parts) + ": " if parts else "") + message)


class EncodeError(FbaError):
    """A sequence the encoder cannot represent (values beyond the coder's range, and the like)."""
