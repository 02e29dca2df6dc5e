"""Writing exported frames so that a cancelled or failed export leaves no broken file behind.

Why a separate module: the rule "frames go to a hidden partial file (or folder) beside the target, and
only a finished export is renamed into place" lives here once, for MP4 and PNG alike, with no Qt.
MP4 is written through imageio-ffmpeg (H.264, yuv420p, so sizes must be even).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

KINDS = ("mp4", "png")


class ExportError(ValueError):
    """An export that cannot start or finish; names the path."""


class _Writer:
    def __init__(self, path: "str | os.PathLike[str]", size: tuple[int, int]) -> None:
        self.path = Path(path)
        self.size = (int(size[0]), int(size[1]))
        if self.size[0] < 16 or self.size[1] < 16:
            raise ExportError(f"{self.path}: frame size {self.size[0]}x{self.size[1]} is too small (16x16 at least)")
        if not self.path.parent.is_dir():
            raise ExportError(f"{self.path}: folder {self.path.parent} does not exist")
        self.frames = 0

    def _check(self, img: np.ndarray) -> np.ndarray:
        img = np.asarray(img)
        if img.shape[:2] != (self.size[1], self.size[0]):
            w, h = self.size
            raise ExportError(f"{self.path}: frame {self.frames} is {img.shape[1]}x{img.shape[0]}, expected {w}x{h}")
        return np.ascontiguousarray(img[..., :3]).astype(np.uint8)


class VideoWriter(_Writer):
    def __init__(self, path: "str | os.PathLike[str]", size: tuple[int, int], fps: float) -> None:
        super().__init__(path, size)
        if self.size[0] % 2 or self.size[1] % 2:
            raise ExportError(f"{self.path}: H.264 needs an even frame size, got {self.size[0]}x{self.size[1]}")
        import imageio.v2 as imageio  # noqa: PLC0415  (ffmpeg is only needed when exporting)

        self.partial = self.path.with_name(f".{self.path.name}.partial{self.path.suffix or '.mp4'}")
        self._w = imageio.get_writer(self.partial, format="FFMPEG", mode="I", fps=float(fps), codec="libx264",
                                     pixelformat="yuv420p", macro_block_size=2, quality=8,
                                     ffmpeg_log_level="error")

    def append(self, img: np.ndarray) -> None:
        self._w.append_data(self._check(img))
        self.frames += 1

    def commit(self) -> Path:
        self._w.close()
        os.replace(self.partial, self.path)
        return self.path

    def abort(self) -> None:
        try:
            self._w.close()
        finally:
            self.partial.unlink(missing_ok=True)


class PngWriter(_Writer):
    """``frame_00000.png`` ... in the folder ``path`` (which must not exist yet, or be empty)."""

    def __init__(self, path: "str | os.PathLike[str]", size: tuple[int, int]) -> None:
        super().__init__(path, size)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise ExportError(f"{self.path}: exists and is not an empty folder; choose a new folder for the frames")
        self.partial = self.path.with_name(f".{self.path.name}.partial")
        shutil.rmtree(self.partial, ignore_errors=True)
        self.partial.mkdir()

    def append(self, img: np.ndarray) -> None:
        import imageio.v2 as imageio  # noqa: PLC0415

        imageio.imwrite(self.partial / f"frame_{self.frames:05d}.png", self._check(img))
        self.frames += 1

    def commit(self) -> Path:
        if self.path.exists():
            self.path.rmdir()  # empty, checked at the start
        os.replace(self.partial, self.path)
        return self.path

    def abort(self) -> None:
        shutil.rmtree(self.partial, ignore_errors=True)


def make_writer(kind: str, path: "str | os.PathLike[str]", size: tuple[int, int], fps: float) -> _Writer:
    if kind == "mp4":
        return VideoWriter(path, size, fps)
    if kind == "png":
        return PngWriter(path, size)
    raise ExportError(f"{path}: unknown export kind {kind!r} (one of {', '.join(KINDS)})")


def write_frames(
    frames: Iterable[np.ndarray],
    n_frames: int,
    writer: _Writer,
    progress: Callable[[int, int], None] | None = None,
    cancel: Callable[[], bool] | None = None,
) -> Path | None:
    """Feed ``frames`` to ``writer``; returns the finished path, or None when cancelled (nothing left behind).
    Any error also removes the partial output before it propagates."""
    try:
        for i, img in enumerate(frames):
            if cancel is not None and cancel():
                writer.abort()
                return None
            writer.append(img)
            if progress is not None:
                progress(i + 1, n_frames)
        if cancel is not None and cancel():
            writer.abort()
            return None
        return writer.commit()
    except BaseException:
        writer.abort()
        raise
