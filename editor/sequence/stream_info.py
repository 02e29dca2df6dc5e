"""The stream info panel: frames, frame rate, coding mode, quantiser, I/P planes, bits per frame over
time (a plot) and kbit/s per FAP group, for the bitstream last opened or saved."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import (
    QDockWidget,
    QHeaderView,
    QLabel,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from editor.sequence.stream_model import StreamSummary


class StreamInfoWidget(QWidget):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.summary: StreamSummary | None = None
        self.info = QLabel("No bitstream: open an .fba file or save the sequence as a bitstream.")
        self.info.setWordWrap(True)
        self.plot = pg.PlotWidget()
        self.plot.setLabel("left", "bits")
        self.plot.setLabel("bottom", "frame")
        self.plot.setTitle("bits per frame (I-planes orange)")
        self.plot.setMinimumHeight(100)
        self.bars = pg.BarGraphItem(x=[], height=[], width=0.9, brush="#3c6fd8")
        self.i_bars = pg.BarGraphItem(x=[], height=[], width=0.9, brush="#e8a400")
        self.plot.addItem(self.bars)
        self.plot.addItem(self.i_bars)
        self.groups = QTableWidget(0, 2)
        self.groups.setHorizontalHeaderLabels(["FAP group", "kbit/s"])
        self.groups.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        self.groups.verticalHeader().setVisible(False)
        self.groups.verticalHeader().setDefaultSectionSize(20)
        self.groups.setMinimumHeight(4 * 20 + 28)  # scrolls when the dock is short; 11 rows when it is not
        lay = QVBoxLayout(self)
        lay.addWidget(self.info)
        lay.addWidget(self.plot, 2)
        lay.addWidget(self.groups, 1)

    def show_summary(self, s: StreamSummary | None, title: str = "") -> None:
        self.summary = s
        if s is None:
            self.info.setText(title or "No bitstream.")
            self.bars.setOpts(x=[], height=[])
            self.i_bars.setOpts(x=[], height=[])
            self.groups.setRowCount(0)
            return
        head = f"<b>{title}</b><br>" if title else ""
        self.info.setText(head + "<br>".join(s.lines()))
        bpf = np.asarray(s.bits_per_frame, dtype=np.float64)
        x = np.arange(len(bpf))
        intra = np.asarray(s.intra, dtype=bool)
        if len(intra) != len(bpf):
            intra = np.zeros(len(bpf), bool)
        self.bars.setOpts(x=x[~intra], height=bpf[~intra])
        self.i_bars.setOpts(x=x[intra], height=bpf[intra])
        # a new stream gets its own axes, whatever the user zoomed to on the last one
        top = float(bpf.max(initial=0.0)) or 1.0
        self.plot.setRange(xRange=(-0.5, max(len(bpf), 1) - 0.5), yRange=(0.0, top), padding=0.02)
        rows = list(s.group_kbps.items()) + [("headers, masks, ranges", s.other_kbps)]
        self.groups.setRowCount(len(rows))
        for r, (name, kbps) in enumerate(rows):
            self.groups.setItem(r, 0, QTableWidgetItem(name))
            self.groups.setItem(r, 1, QTableWidgetItem(f"{kbps:.3f}"))


class StreamInfoDock(QDockWidget):
    def __init__(self, widget: StreamInfoWidget, parent: QWidget | None = None) -> None:
        super().__init__("Stream info", parent)
        self.setObjectName("stream_info_dock")
        self.panel = widget
        self.setWidget(widget)
