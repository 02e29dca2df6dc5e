"""The timeline dock: transport (play/pause/loop, frame counter), keyframe tools, a key strip and the
curves of the selected FAPs over time (pyqtgraph).

Views and controllers only: every edit becomes a command of ``editor.sequence.model`` pushed on the
window's undo stack; the frame shown follows ``SequenceDocument.playhead``; playback asks the Qt-free
``PlaybackClock`` which frame is due, so a slow render drops frames instead of drifting, and the
status line says how many were dropped.

Mouse: click a key (Ctrl/Shift-click adds) on the key strip, drag it sideways to shift the selection;
drag a point of a curve up or down to change that FAP at that key (one drag is one undo step).

Why one module of some 580 lines: the transport, key strip and curves share the document's selection and
the playhead's drag state; the models they draw are Qt-free in `model` and `playback`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QUndoStack
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDockWidget,
    QDoubleSpinBox,
    QGraphicsItem,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QSizePolicy,
    QSpinBox,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from codec.faps import FAPS
from editor.pose import clamp_range
from editor.sequence.commands import push
from editor.sequence.model import (
    HIGH_LEVEL_CURVES,
    DeleteKeys,
    MoveKeys,
    RecordKey,
    SequenceDocument,
    SetFps,
    SetInterp,
    SetKeyValue,
    SetLength,
    curve_values,
)
from editor.sequence.playback import PlaybackClock
from muscles.keyframes import INTERPOLATIONS, KeyframeError

#: (values68, viseme4, expression6) of the pose being edited, for "record key".
PoseSource = Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]]
#: Shows a frame (the window writes it into its pose model, which re-renders).
FrameSink = Callable[[np.ndarray, np.ndarray, np.ndarray], None]

_drag_ids = itertools.count(1)
#: While playback drops frames, the timeline's playhead and counter are redrawn at most this often (s):
#: repainting them costs as much as a good part of a frame on software rendering, the face comes first.
SLOW_VIEW_PERIOD = 0.1
#: While playing at all, they are redrawn at most this often (s): measured under load on software GL,
#: moving the two playhead lines cost about as much as rendering the face (the plots' scenes repaint).
PLAYING_VIEW_PERIOD = 0.25
#: the live frame-rate report while playing is rewritten this often (s)
RATE_PERIOD = 0.5
_CACHE = QGraphicsItem.CacheMode.DeviceCoordinateCache


def _curve_name(n: int) -> str:
    return HIGH_LEVEL_CURVES[n][0] if n in HIGH_LEVEL_CURVES else f"{n} {FAPS[n - 1].name}"


class _CurvePoints(pg.ScatterPlotItem):
    """Key points of one FAP's curve; a vertical drag reports (frame, value, drag id) to ``on_drag``."""

    def __init__(self, fap_number: int, on_drag: Callable[[int, int, float, int], None], **kw) -> None:
        super().__init__(**kw)
        self.fap_number = fap_number
        self.on_drag = on_drag
        self._frame: int | None = None
        self._drag = 0

    def mouseDragEvent(self, ev) -> None:  # noqa: N802 (pyqtgraph's name)
        if ev.button() != Qt.MouseButton.LeftButton:
            ev.ignore()
            return
        if ev.isStart():
            pts = self.pointsAt(ev.buttonDownPos())
            if len(pts) == 0:
                ev.ignore()
                return
            self._frame = int(round(pts[0].pos().x()))
            self._drag = next(_drag_ids)
            vb = self.getViewBox()
            if vb is not None:
                vb.disableAutoRange()  # the axes hold still under the mouse while the value changes
        if self._frame is None:
            ev.ignore()
            return
        ev.accept()
        self.on_drag(self.fap_number, self._frame, float(ev.pos().y()), self._drag)
        if ev.isFinish():
            self._frame = None
            vb = self.getViewBox()
            if vb is not None:
                vb.enableAutoRange(axis=pg.ViewBox.YAxis)


class _KeyMarkers(pg.ScatterPlotItem):
    """Keys on the strip: click selects, a horizontal drag shifts the selected keys on release."""

    def __init__(self, timeline: "TimelineWidget", **kw) -> None:
        super().__init__(**kw)
        self.timeline = timeline
        self._from: int | None = None
        self.setAcceptHoverEvents(True)  # pyqtgraph sends hover events only to items that accept them

    def mouseClickEvent(self, ev) -> None:  # noqa: N802
        pts = self.pointsAt(ev.pos())
        if ev.button() != Qt.MouseButton.LeftButton or len(pts) == 0:
            ev.ignore()
            return
        ev.accept()
        add = bool(ev.modifiers() & (Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier))
        self.timeline.click_key(int(round(pts[0].pos().x())), add)

    def hoverEvent(self, ev) -> None:  # noqa: N802 (pyqtgraph's name)
        """Claim the drag over a key: pyqtgraph hands a drag to the first item that claimed it while hovering,
        and the movable playhead claims it too, so a key under the playhead would move the playhead."""
        super().hoverEvent(ev)
        if not ev.isExit() and len(self.pointsAt(ev.pos())):
            ev.acceptDrags(Qt.MouseButton.LeftButton)
            ev.acceptClicks(Qt.MouseButton.LeftButton)

    def mouseDragEvent(self, ev) -> None:  # noqa: N802
        if ev.button() != Qt.MouseButton.LeftButton:
            ev.ignore()
            return
        if ev.isStart():
            pts = self.pointsAt(ev.buttonDownPos())
            if len(pts) == 0:
                ev.ignore()
                return
            self._from = int(round(pts[0].pos().x()))
            if self._from not in self.timeline.doc.selected_keys:
                self.timeline.click_key(self._from, False)
        if self._from is None:
            ev.ignore()
            return
        ev.accept()
        if ev.isFinish():
            delta = int(round(ev.pos().x())) - self._from
            self._from = None
            if delta:
                self.timeline.shift_selected(delta)


class TimelineWidget(QWidget):
    """Transport, key tools, key strip and curves for one SequenceDocument."""

    message = Signal(str)  # status text (drops, refused edits) for the window's status bar

    def __init__(
        self,
        doc: SequenceDocument,
        undo_stack: QUndoStack,
        pose_source: PoseSource | None = None,
        frame_sink: FrameSink | None = None,
        now: Callable[[], float] = time.monotonic,
        parent: QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.doc = doc
        self.undo_stack = undo_stack
        self.pose_source = pose_source
        self.frame_sink = frame_sink
        self.now = now
        self.clock: PlaybackClock | None = None
        self._view_time = float("-inf")  # when the playhead was last drawn
        self._view_pending = False
        self._rate_time = float("-inf")  # when the live frame rate was last reported
        self._reported_drops = 0
        self.timer = QTimer(self)
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(self._on_tick)
        self.differs = False
        self._build()
        doc.changed.connect(self._on_changed)
        doc.playhead_changed.connect(self._on_playhead)
        doc.selection_changed.connect(self._on_selection)
        self._on_changed()
        self._on_playhead(doc.playhead)

    # ---------------------------------------------------------------- layout
    def _build(self) -> None:
        self.play_button = QPushButton("Play")
        self.play_button.setCheckable(True)
        self.play_button.toggled.connect(self.set_playing)
        self.loop_box = QCheckBox("Loop")
        self.autokey_box = QCheckBox("Auto-key")
        self.autokey_box.setToolTip("every edit of the pose records a key at the playhead (as animation tools do)")
        self.differs_label = QLabel("")
        self.differs_label.setStyleSheet("color: #d06000; font-weight: bold")
        #: show every frame, slower than real time if rendering cannot keep up (else frames are dropped to
        #: keep time); the window's View > Play every frame sets it
        self.every_frame = False
        self.frame_spin = QSpinBox()
        self.frame_spin.setKeyboardTracking(False)
        self.frame_spin.valueChanged.connect(self.doc.set_playhead)
        self.count_label = QLabel()
        self.length_spin = QSpinBox()
        self.length_spin.setRange(1, 1_000_000)
        self.length_spin.setKeyboardTracking(False)
        self.length_spin.setSuffix(" frames")
        self.length_spin.setToolTip("length of the animation")
        self.length_spin.valueChanged.connect(self.set_length)
        self.fps_spin = QDoubleSpinBox()
        self.fps_spin.setRange(0.5, 240.0)
        self.fps_spin.setDecimals(3)
        self.fps_spin.setKeyboardTracking(False)
        self.fps_spin.setSuffix(" fps")
        self.fps_spin.setToolTip("frame rate of the animation (playback and saved streams)")
        self.fps_spin.valueChanged.connect(self.set_fps)
        self.status_label = QLabel()
        # long messages must not widen the window: the label takes the room that is left
        self.status_label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.status_label.setMinimumWidth(120)
        self.record_button = QPushButton("Record key")
        self.record_button.clicked.connect(self.record_key)
        self.delete_button = QPushButton("Delete keys")
        self.delete_button.clicked.connect(self.delete_selected)
        self.left_button = QPushButton("◀ Shift")
        self.left_button.clicked.connect(lambda: self.shift_selected(-1))
        self.right_button = QPushButton("Shift ▶")
        self.right_button.clicked.connect(lambda: self.shift_selected(1))
        self.interp_combo = QComboBox()
        self.interp_combo.addItems(list(INTERPOLATIONS))
        self.interp_combo.setToolTip("interpolation from the selected keys to the next key")
        self.interp_combo.activated.connect(lambda i: self.set_interp(INTERPOLATIONS[i]))

        bar = QHBoxLayout()
        for w in (self.play_button, self.loop_box, QLabel("frame"), self.frame_spin, self.count_label,
                  QLabel("length"), self.length_spin, self.fps_spin):
            bar.addWidget(w)
        bar.addSpacing(12)
        for w in (self.record_button, self.delete_button, self.left_button, self.right_button, self.interp_combo):
            bar.addWidget(w)
        bar.addWidget(self.status_label, 1)

        self.fap_list = QListWidget()
        self.fap_list.setSelectionMode(QListWidget.SelectionMode.ExtendedSelection)
        for f in FAPS[2:]:
            it = QListWidgetItem(f"{f.number} {f.name}")
            it.setData(Qt.ItemDataRole.UserRole, f.number)
            self.fap_list.addItem(it)
        for number, (label, _, _) in HIGH_LEVEL_CURVES.items():  # the high-level values after the FAPs
            it = QListWidgetItem(label)
            it.setData(Qt.ItemDataRole.UserRole, number)
            it.setToolTip("0..63; interpolated between keys (a cross-fade where the selects differ)")
            self.fap_list.addItem(it)
        self.fap_list.itemSelectionChanged.connect(self._on_fap_list)
        self.fap_list.setMaximumWidth(220)

        self.keys_plot = pg.PlotWidget()
        self.keys_plot.setFixedHeight(64)
        self.keys_plot.setMouseEnabled(x=True, y=False)
        # both plots get a left axis of the same width, so that their frames line up (the key strip's
        # axis is blank): pyqtgraph's x-link aligns the views by screen position
        keys_axis = self.keys_plot.getAxis("left")
        keys_axis.setStyle(showValues=False)
        keys_axis.setTicks([[]])
        keys_axis.setWidth(56)
        keys_axis.setLabel("keys")
        self.keys_plot.setYRange(-1, 1)
        self.keys_plot.getPlotItem().setMenuEnabled(False)
        self.key_markers = _KeyMarkers(self, size=12, symbol="d", pen=pg.mkPen("k"))
        self.key_markers.setZValue(20)  # above the playhead: a key under the playhead is still draggable
        self.key_markers.setCacheMode(_CACHE)
        self.keys_plot.addItem(self.key_markers)
        self.keys_playhead = pg.InfiniteLine(0, movable=True, pen=pg.mkPen("r", width=2))
        self.keys_playhead.sigPositionChanged.connect(lambda line: self.doc.set_playhead(int(round(line.value()))))
        self.keys_plot.addItem(self.keys_playhead)

        self.curves_plot = pg.PlotWidget()
        self.curves_plot.setLabel("left", "FAPU")
        self.curves_plot.getAxis("left").setWidth(56)
        self.curves_plot.setMinimumHeight(100)
        self.curves_plot.setLabel("bottom", "frame")
        self.curves_plot.addLegend(offset=(5, 5))
        self.curves_plot.setXLink(self.keys_plot)
        self.curves_plot.getPlotItem().setMenuEnabled(False)
        self.curves_playhead = pg.InfiniteLine(0, movable=False, pen=pg.mkPen("r", width=1))
        self.curves_plot.addItem(self.curves_playhead)
        self.curve_items: dict[int, tuple[pg.PlotDataItem, _CurvePoints]] = {}
        for plot in (self.keys_plot, self.curves_plot):
            plot.scene().sigMouseClicked.connect(lambda ev, plot=plot: self._on_plot_click(plot, ev))

        plots = QWidget()
        pl = QVBoxLayout(plots)
        pl.setContentsMargins(0, 0, 0, 0)
        pl.addWidget(self.keys_plot)
        pl.addWidget(self.curves_plot, 1)
        side = QWidget()  # auto-key and the pose-differs marker sit above the curve list, not in the full bar
        sl = QVBoxLayout(side)
        sl.setContentsMargins(0, 0, 0, 0)
        sl.addWidget(self.autokey_box)
        sl.addWidget(self.differs_label)
        sl.addWidget(self.fap_list, 1)
        side.setMaximumWidth(220)
        split = QSplitter()
        split.addWidget(side)
        split.addWidget(plots)
        split.setStretchFactor(1, 1)

        lay = QVBoxLayout(self)
        lay.addLayout(bar)
        lay.addWidget(split, 1)

    # ---------------------------------------------------------------- document -> view
    def _on_changed(self) -> None:
        doc = self.doc
        self.frame_spin.blockSignals(True)
        self.frame_spin.setRange(0, doc.length - 1)
        self.frame_spin.blockSignals(False)
        self.length_spin.blockSignals(True)
        self.length_spin.setValue(doc.length)
        self.length_spin.blockSignals(False)
        self.fps_spin.blockSignals(True)
        self.fps_spin.setValue(doc.fps)
        self.fps_spin.blockSignals(False)
        self.count_label.setText(f"/ {doc.length - 1}  ({len(doc.track)} keys)")
        self.count_label.setToolTip(f"{doc.length} frames at {doc.fps:g} fps, {len(doc.track)} keys")
        self._draw_keys()
        self._draw_curves()
        if getattr(self, "_framed", None) != (id(doc.track), doc.length):
            self._framed = (id(doc.track), doc.length)  # re-frame on a new animation or length, not on edits
            self.keys_plot.setXRange(0, max(doc.length - 1, 1), padding=0.02)
        if self.clock is not None:
            self.clock.n_frames = doc.length
        self._show_frame(doc.playhead)

    def _draw_keys(self) -> None:
        frames = self.doc.track.frames
        brushes = [pg.mkBrush("#e8a400" if f in self.doc.selected_keys else "#3c6fd8") for f in frames]
        self.key_markers.setData(x=frames, y=[0] * len(frames), brush=brushes)

    def _draw_curves(self) -> None:
        seq = self.doc.sequence()
        frames = np.array(self.doc.track.frames, dtype=np.int64)
        wanted = list(self.doc.selected_faps)
        for n in list(self.curve_items):
            if n not in wanted:
                line, pts = self.curve_items.pop(n)
                self.curves_plot.removeItem(line)
                self.curves_plot.removeItem(pts)
        x = np.arange(len(seq))
        for i, n in enumerate(wanted):
            color = pg.intColor(i, hues=max(len(wanted), 6))
            if n not in self.curve_items:
                line = pg.PlotDataItem(pen=pg.mkPen(color, width=2), name=_curve_name(n))
                pts = _CurvePoints(n, self._on_point_drag, size=9, pen=pg.mkPen("k"), brush=pg.mkBrush(color))
                # cached: while playing only the playhead moves, and the curves are blitted, not redrawn
                line.curve.setCacheMode(_CACHE)
                pts.setCacheMode(_CACHE)
                self.curves_plot.addItem(line)
                self.curves_plot.addItem(pts)
                self.curve_items[n] = (line, pts)
            line, pts = self.curve_items[n]
            y = curve_values(seq, n)
            line.setData(x, y)
            kf = frames[frames < len(seq)]
            pts.setData(x=kf, y=y[kf], size=9 if len(kf) <= 60 else 5)  # a stream has a key per frame

    def _on_playhead(self, frame: int) -> None:
        self._show_frame(frame)
        c = self.clock
        period = SLOW_VIEW_PERIOD if c is not None and c.dropped else PLAYING_VIEW_PERIOD
        if self.playing and c is not None and self.now() - self._view_time < period:
            self._view_pending = True  # the face first, the timeline a few times a second
            return
        self._show_playhead(frame)

    def _show_playhead(self, frame: int) -> None:
        self._view_time, self._view_pending = self.now(), False
        self.frame_spin.blockSignals(True)
        self.frame_spin.setValue(frame)
        self.frame_spin.blockSignals(False)
        self.keys_playhead.blockSignals(True)
        self.keys_playhead.setValue(frame)
        self.keys_playhead.blockSignals(False)
        self.curves_playhead.setValue(frame)

    def _show_frame(self, frame: int) -> None:
        if self.frame_sink is not None and len(self.doc.track):
            if self.differs and not self.playing:
                text = "the pose's change was not keyed and is gone: Record key (Ctrl+K) or Auto-key keeps edits"
                self._status(text)
                self.message.emit(text)  # the window's status bar has the room the timeline's label lacks
            self.frame_sink(*self.doc.frame(frame))
        self.update_differs()

    # ---------------------------------------------------------------- pose differs from the animation
    def pose_differs(self) -> bool:
        """The pose being edited is not what the animation shows at the playhead (an edit not keyed yet)."""
        if self.pose_source is None or not len(self.doc.track):
            return False
        have = self.pose_source()
        want = self.doc.frame(self.doc.playhead)
        return not all(np.array_equal(np.asarray(a)[s], np.asarray(b)[s])
                       for a, b, s in zip(have, want, (slice(2, None), slice(0, 3), slice(0, 4))))

    def update_differs(self) -> None:
        """The marker: an orange playhead and a note while the pose differs from the key (or the animation)."""
        self.differs = self.pose_differs()
        at_key = self.doc.playhead in self.doc.track
        self.differs_label.setText(("◆ pose differs from the key" if at_key else "◆ pose not keyed")
                                   if self.differs else "")
        self.differs_label.setToolTip("Record key (Ctrl+K) keeps the change; moving the playhead drops it"
                                      if self.differs else "")
        if getattr(self, "_pen_differs", None) != self.differs:  # repaint the strip only when it changes
            self._pen_differs = self.differs
            self.keys_playhead.setPen(pg.mkPen("#ff8000" if self.differs else "r", width=3 if self.differs else 2))

    def _on_selection(self) -> None:
        self._draw_keys()
        sel = set(self.doc.selected_faps)
        self.fap_list.blockSignals(True)
        for r in range(self.fap_list.count()):
            it = self.fap_list.item(r)
            it.setSelected(it.data(Qt.ItemDataRole.UserRole) in sel)
        self.fap_list.blockSignals(False)
        self._draw_curves()
        keys = sorted(self.doc.selected_keys)
        if keys:
            self.interp_combo.setCurrentText(self.doc.track[keys[0]].interp)

    def _on_fap_list(self) -> None:
        nums = [it.data(Qt.ItemDataRole.UserRole) for it in self.fap_list.selectedItems()]
        self.doc.select_faps(sorted(nums))

    # ---------------------------------------------------------------- edits (controllers)
    def _push(self, make: Callable[[], object]) -> bool:
        try:
            cmd = make()
        except KeyframeError as e:
            self.message.emit(str(e))
            self._status(str(e))
            return False
        push(self.undo_stack, cmd)
        return True

    def record_key(self) -> None:
        if self.pose_source is None:
            return
        values, vis, expr = self.pose_source()
        self._push(lambda: RecordKey(self.doc, self.doc.playhead, values, vis, expr))
        self.doc.select_keys([self.doc.playhead])

    def delete_selected(self) -> None:
        keys = self.doc.selected_keys or ({self.doc.playhead} & set(self.doc.track.frames))
        if keys:
            self._push(lambda: DeleteKeys(self.doc, keys))

    def shift_selected(self, delta: int) -> None:
        if self.doc.selected_keys:
            self._push(lambda: MoveKeys(self.doc, self.doc.selected_keys, delta))

    def set_interp(self, interp: str) -> None:
        if self.doc.selected_keys:
            self._push(lambda: SetInterp(self.doc, self.doc.selected_keys, interp))

    def _on_plot_click(self, plot: pg.PlotWidget, ev) -> None:
        """A click on the plots' background (not on a key) moves the playhead there."""
        if ev.isAccepted() or ev.button() != Qt.MouseButton.LeftButton:
            return
        vb = plot.getPlotItem().getViewBox()
        if not vb.sceneBoundingRect().contains(ev.scenePos()):
            return
        self.doc.set_playhead(int(round(vb.mapSceneToView(ev.scenePos()).x())))

    def set_length(self, length: int) -> None:
        if length != self.doc.length and not self._push(lambda: SetLength(self.doc, length)):
            self.length_spin.blockSignals(True)
            self.length_spin.setValue(self.doc.length)
            self.length_spin.blockSignals(False)

    def set_fps(self, fps: float) -> None:
        if abs(fps - self.doc.fps) > 5e-4:
            self._push(lambda: SetFps(self.doc, round(fps, 3)))

    def click_key(self, frame: int, add: bool) -> None:
        self.doc.select_keys([frame], add=add)
        self.doc.set_playhead(frame)

    def _on_point_drag(self, fap_number: int, frame: int, value: float, drag: int) -> None:
        if fap_number in HIGH_LEVEL_CURVES:
            self._status("high-level values are edited in the High level panel and recorded as a key")
            return
        v = clamp_range(fap_number, value)
        self._push(lambda: SetKeyValue(self.doc, frame, fap_number, v, drag=drag))

    # ---------------------------------------------------------------- playback
    def set_playing(self, on: bool) -> None:
        if self.play_button.isChecked() != on:
            self.play_button.setChecked(on)  # re-enters through toggled
            return
        if on:
            self.clock = PlaybackClock(self.doc.fps, self.doc.length, now=self.now, loop=self.loop_box.isChecked(),
                                       every_frame=self.every_frame)
            self._rate_time, self._reported_drops = self.now(), 0
            self.clock.start(self.doc.playhead)
            self.doc.set_playhead(self.clock._start)
            self.timer.start(max(1, int(500 / self.doc.fps)))  # two ticks per frame period
            self.play_button.setText("Pause")
            self._status(f"playing at {self.doc.fps:g} fps")
        else:
            was_playing = self.timer.isActive()
            self.timer.stop()
            self.play_button.setText("Play")
            if self._view_pending:
                self._show_playhead(self.doc.playhead)
            if self.clock is not None and was_playing:  # stopping what is not playing keeps the last report
                self.clock.stop()
                self._status(self._play_report())

    def _status(self, text: str) -> None:
        self.status_label.setText(text)
        self.status_label.setToolTip(text)  # the label may be too narrow for all of it

    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def _play_report(self) -> str:
        c = self.clock
        if c is None:
            return ""
        text = f"played {c.shown} frames at {c.achieved_fps():.1f} fps of {c.fps:g}"
        if c.every_frame:
            text += " (every frame)"
        if c.dropped:
            text += f"; dropped {c.dropped} frames to keep time"
        return text

    def _on_tick(self) -> None:
        c = self.clock
        if c is None:
            return
        c.loop = self.loop_box.isChecked()
        t = c.tick()
        if t.changed:
            self.doc.set_playhead(t.frame)
            # the rate really shown, not the stream's: twice a second, and at once when frames were dropped
            if self.now() - self._rate_time >= RATE_PERIOD or c.dropped != self._reported_drops:
                self._rate_time, self._reported_drops = self.now(), c.dropped
                text = f"showing {c.recent_fps():.1f} fps of {c.fps:g}"
                if c.dropped:
                    text += f"; dropped {c.dropped} frames to keep time (rendering is slower)"
                elif c.every_frame:
                    text += " (every frame)"
                self._status(text)
        elif self._view_pending and self.now() - self._view_time >= PLAYING_VIEW_PERIOD:
            self._show_playhead(self.doc.playhead)  # a frame held longer than the period: catch up now
        if t.finished:
            self.set_playing(False)


class TimelineDock(QDockWidget):
    def __init__(self, timeline: TimelineWidget, parent: QWidget | None = None) -> None:
        super().__init__("Timeline", parent)
        self.setObjectName("timeline_dock")
        self.timeline = timeline
        self.setWidget(timeline)
