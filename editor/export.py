"""Export video (MP4) or PNG frames of the animation at a chosen size, with a cancellable progress dialog.

Frames are rendered off screen with the window's own scene (its face, rig and library: the same
``scene.resolve`` and ``scene.deform`` the viewport uses) and its current camera, with multisampling,
so the export looks like the viewport, only sharper. ``editor.export_writer`` guarantees that a
cancelled export leaves nothing under the target name.

UNVERIFIED seam: the issue plans ``muscles.render.render_sequence`` for this; when it lands, the frame
source below should become a call to it (one renderer), and this module keeps the dialog only.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QApplication,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QProgressDialog,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from codec.sequence import FapSequence
from editor.export_writer import ExportError, make_writer, write_frames
from editor.pose import PoseState
from editor.sequence_model import SequenceDocument

KIND_LABELS = {"mp4": "MP4 video (H.264)", "png": "PNG frames (a folder)"}


def render_frames(window, seq: FapSequence, size: tuple[int, int], multi_samples: int = 4) -> Iterator[np.ndarray]:
    """Each frame of ``seq`` as an (h, w, 3) uint8 image, rendered off screen with the window's scene."""
    import pyvista as pv  # noqa: PLC0415

    scene = window.scene
    face = scene.face
    tri = np.asarray(face.triangles, dtype=np.int64)
    faces = np.hstack([np.full((len(tri), 1), 3, np.int64), tri]).ravel()
    mesh = pv.PolyData(np.asarray(face.points, dtype=np.float64).copy(), faces)
    mesh.point_data["rgb"] = np.asarray(face.colors, dtype=np.uint8).reshape(-1, 3)
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    try:
        pl.render_window.SetMultiSamples(multi_samples)
        bg = window.viewport.plotter.background_color
        pl.set_background(bg)
        pl.add_mesh(mesh, scalars="rgb", rgb=True, smooth_shading=True, specular=0.15, specular_power=20,
                    show_scalar_bar=False)
        src = window.viewport.plotter.camera
        cam = pl.camera
        cam.position, cam.focal_point, cam.up = src.position, src.focal_point, src.up
        cam.view_angle = src.view_angle
        pl.renderer.ResetCameraClippingRange()
        held = seq.held()
        for i in range(len(seq)):
            state = PoseState(tuple(int(v) for v in held.values[i]), tuple(int(v) for v in held.viseme[i]),
                              tuple(int(v) for v in held.expression[i]))
            mesh.points[:] = scene.deform(scene.resolve(state))
            mesh.GetPoints().Modified()
            pl.render()
            yield np.asarray(pl.screenshot(return_img=True))[..., :3]
    finally:
        pl.close()


def export_sequence(window, seq: FapSequence, path: "str | os.PathLike[str]", kind: str, size: tuple[int, int],
                    progress=None, cancel=None) -> Path | None:
    """Render and write; None when cancelled. ExportError for a bad target (before anything is rendered)."""
    writer = make_writer(kind, path, size, float(seq.fps))
    return write_frames(render_frames(window, seq, size), len(seq), writer, progress, cancel)


class ExportDialog(QDialog):
    def __init__(self, window, doc: SequenceDocument, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Export video / PNG frames")
        self.window_ = window
        self.doc = doc
        self.result_path: Path | None = None
        self.kind = QComboBox()
        for k, label in KIND_LABELS.items():
            self.kind.addItem(label, k)
        self.width_box = QSpinBox()
        self.height_box = QSpinBox()
        for box, v in ((self.width_box, 1280), (self.height_box, 800)):
            box.setRange(16, 7680)
            box.setSingleStep(2)
            box.setValue(v)
        self.path_edit = QLineEdit(self._default_path("mp4"))
        browse = QPushButton("Browse…")
        browse.clicked.connect(self._browse)
        self.kind.currentIndexChanged.connect(lambda _i: self.path_edit.setText(self._default_path(self.kind_key())))
        row = QHBoxLayout()
        row.addWidget(self.path_edit, 1)
        row.addWidget(browse)
        size_row = QHBoxLayout()
        size_row.addWidget(self.width_box)
        size_row.addWidget(QLabel("×"))
        size_row.addWidget(self.height_box)
        form = QFormLayout()
        form.addRow("format", self.kind)
        form.addRow("size (pixels)", size_row)
        form.addRow("save to", row)
        self.note = QLabel(f"{doc.length} frames at {doc.fps:g} fps")
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Cancel)
        self.export_button = self.buttons.addButton("Export", QDialogButtonBox.ButtonRole.AcceptRole)
        self.buttons.accepted.connect(self.run)
        self.buttons.rejected.connect(self.reject)
        lay = QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(self.note)
        lay.addWidget(self.buttons)
        self.progress: QProgressDialog | None = None
        self.cancel_after: int | None = None  # tests: press Cancel once this many frames are written

    def kind_key(self) -> str:
        return self.kind.currentData()

    def _default_path(self, kind: str) -> str:
        base = Path(self.doc.source).with_suffix("") if self.doc.source else Path.cwd() / self.doc.track.name
        return str(base.with_name(base.name + ("_frames" if kind == "png" else ".mp4")))

    def _browse(self) -> None:
        if self.kind_key() == "png":
            path = QFileDialog.getExistingDirectory(self, "Folder for the PNG frames (new or empty)")
        else:
            path, _ = QFileDialog.getSaveFileName(self, "Export video", self.path_edit.text(), "MP4 video (*.mp4)")
        if path:
            self.path_edit.setText(path)

    def frame_size(self) -> tuple[int, int]:
        return self.width_box.value(), self.height_box.value()

    def run(self) -> Path | None:
        """Export with a modal, cancellable progress dialog; the dialog closes on success."""
        seq = self.doc.sequence()
        n = len(seq)
        self.progress = QProgressDialog("Rendering frames…", "Cancel", 0, n, self)
        self.progress.setWindowTitle("Export")
        self.progress.setWindowModality(Qt.WindowModality.WindowModal)
        self.progress.setMinimumDuration(0)
        self.progress.setValue(0)

        def progress(i: int, total: int) -> None:
            self.progress.setValue(i)
            self.progress.setLabelText(f"Rendering frame {i} of {total}…")
            if self.cancel_after is not None and i >= self.cancel_after:
                self.progress.cancel()
            QApplication.processEvents()

        try:
            out = export_sequence(self.window_, seq, self.path_edit.text(), self.kind_key(), self.frame_size(),
                                  progress, self.progress.wasCanceled)
        except (ExportError, OSError) as e:
            self.progress.close()
            self.note.setText(f"<span style='color:#b00'>{e}</span>")
            return None
        self.progress.close()
        if out is None:
            self.note.setText("export cancelled: nothing was written")
            return None
        self.result_path = out
        self.note.setText(f"exported {n} frames to {out}")
        self.accept()
        return out
