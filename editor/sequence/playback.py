"""The playback clock, with no Qt: which frame to show now, by real elapsed time at the stream's rate.

Why by elapsed time: a timer that adds one frame per tick drifts as soon as one frame takes longer to
render than the frame period; computing the frame from the time since play started keeps the
animation on time and *drops* the frames there was no time to show (and counts them, so the window
can say so). ``now`` is injectable so tests drive a fake clock instead of sleeping.

In *every-frame* mode (``every_frame=True``) no frame is dropped: the next frame is shown when the
previous one is done and a frame period has passed, so the animation runs slower than real time when
rendering cannot keep up. Either way ``achieved_fps`` (since play) and ``recent_fps`` (the last second)
say what was really shown.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Tick:
    frame: int  # the frame to show now
    changed: bool  # a different frame from the last tick
    dropped: int  # frames skipped since the last shown frame (0 when on time)
    finished: bool  # reached the end without looping: playback stopped


class PlaybackClock:
    """Maps real time to frames of an animation of ``n_frames`` at ``fps``."""

    def __init__(
        self, fps: float, n_frames: int, now: Callable[[], float] = time.monotonic, loop: bool = False,
        every_frame: bool = False,
    ) -> None:
        if fps <= 0:
            raise ValueError(f"frame rate must be positive, got {fps}")
        self.fps = float(fps)
        self.n_frames = max(1, int(n_frames))
        self.now = now
        self.loop = loop
        self.every_frame = every_frame
        self.playing = False
        self._shown_at: deque[float] = deque(maxlen=256)  # when recent frames were shown
        self._t0 = 0.0
        self._start = 0
        self._last = 0
        self.shown = 0  # frames shown since play
        self.dropped = 0  # frames dropped since play

    def start(self, frame: int = 0) -> None:
        """Play from ``frame`` (from 0 when at the end and not looping)."""
        frame = int(frame)
        if frame >= self.n_frames - 1 and not self.loop:
            frame = 0
        self._start = min(max(frame, 0), self.n_frames - 1)
        self._t0 = self.now()
        self._t_last = self._t0
        self._last = self._start
        self._shown_at.clear()
        self._shown_at.append(self._t0)
        self.shown = 1
        self.dropped = 0
        self.playing = True

    def stop(self) -> None:
        self.playing = False

    def position(self) -> int:
        """Frames since start by the clock (unbounded)."""
        return self._start + math.floor((self.now() - self._t0) * self.fps + 1e-9)

    def tick(self) -> Tick:
        if not self.playing:
            return Tick(self._last, False, 0, False)
        if self.every_frame:
            return self._tick_every_frame()
        pos = self.position()
        finished = False
        if pos >= self.n_frames:
            if self.loop:
                pos %= self.n_frames
            else:
                pos, finished = self.n_frames - 1, True
        if pos == self._last and not finished:
            return Tick(pos, False, 0, False)
        ahead = (pos - self._last) % self.n_frames if self.loop else pos - self._last
        dropped = max(0, ahead - 1)
        changed = pos != self._last
        self._last = pos
        if changed:
            self._count_shown()
            self.dropped += dropped
        if finished:
            self.playing = False
        return Tick(pos, changed, dropped, finished)

    def _tick_every_frame(self) -> Tick:
        t = self.now()
        if t - self._t_last < 1.0 / self.fps - 1e-9:
            return Tick(self._last, False, 0, False)
        pos = self._last + 1
        if pos >= self.n_frames:
            if not self.loop:
                self.playing = False
                return Tick(self._last, False, 0, True)
            pos = 0
        self._last, self._t_last = pos, t
        self._count_shown()
        return Tick(pos, True, 0, False)

    def _count_shown(self) -> None:
        self.shown += 1
        self._shown_at.append(self.now())

    def recent_fps(self, window: float = 1.0) -> float:
        """Frames shown per second over the last ``window`` seconds (since play when shorter)."""
        t = self.now()
        times = [x for x in self._shown_at if t - x <= window]
        span = min(window, t - self._t0)
        return len(times) / span if span > 0 else 0.0

    def achieved_fps(self) -> float:
        """Frames actually shown per second of playback so far."""
        elapsed = self.now() - self._t0
        return self.shown / elapsed if elapsed > 0 else 0.0
