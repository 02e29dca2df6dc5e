"""Export video (MP4) or PNG frames of the animation at a chosen size, with a cancellable progress dialog.

The frames are rendered by ``muscles.render.render_sequence`` (the project's one off-screen renderer,
which also writes MP4 through imageio-ffmpeg or a PNG folder, and removes its partial output when
cancelled or failed). This module adds the dialog and two adapters that make the export show what the
viewport shows: the window's scene deforms (its face, rig and library; the neutral face when no rig is
loaded) and the pose of each frame is resolved the way the window resolves its pose.
"""

from __future__ import annotations

import os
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

from codec.errors import FbaError
from codec.sequence import FapSequence
from editor.pose import PoseState
from editor.sequence.model import SequenceDocument

KINDS = ("mp4", "png")
KIND_LABELS = {"mp4": "MP4 video (H.264)", "png": "PNG frames (a folder)"}


class ExportError(ValueError):
    """An export that cannot start; names the path."""


class _SceneDeformer:
    """The window's scene in the shape render_sequence expects (``face``, ``deform``)."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self.face = scene.face

    def deform(self, resolved68: np.ndarray) -> np.ndarray:
        return self.scene.deform(np.asarray(np.rint(resolved68), dtype=np.int64))


class _SceneResolver:
    """Resolves each frame as the window resolves its pose (held values, the scene's library)."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self._held: tuple[int, FapSequence] | None = None

    def new_state(self) -> None:
        return None

    def resolve(self, seq: FapSequence, i: int, state=None) -> np.ndarray:
        if self._held is None or self._held[0] != id(seq):
            self._held = (id(seq), seq.held())
        h = self._held[1]
        pose = PoseState(tuple(int(v) for v in h.values[i]), tuple(int(v) for v in seq.viseme[i]),
                         tuple(int(v) for v in seq.expression[i]))
        return self.scene.resolve(pose)


def face_frame_size(face, height: int = 720) -> tuple[int, int]:
    """A frame of the face's own aspect ratio (its width over its height, front view), even for H.264."""
    pts = np.asarray(face.points, dtype=np.float64)
    w, h = np.ptp(pts[:, 0]), np.ptp(pts[:, 1])
    aspect = w / h if h > 0 and w > 0 else 4 / 3
    width = int(round(height * aspect / 2)) * 2
    return max(16, min(width, 7680)), height


def writable_folder(kind: str) -> Path:
    from PySide6.QtCore import QStandardPaths  # noqa: PLC0415

    where = QStandardPaths.StandardLocation
    loc = where.MoviesLocation if kind == "mp4" else where.PicturesLocation
    for cand in (QStandardPaths.writableLocation(loc), str(Path.home())):
        if cand and os.path.isdir(cand) and os.access(cand, os.W_OK):
            return Path(cand)
    return Path.home()


def check_target(path: "str | os.PathLike[str]", kind: str, size: tuple[int, int]) -> Path:
    """The export target, refused (ExportError naming it) before anything is rendered when unusable."""
    p = Path(path)
    if kind not in KINDS:
        raise ExportError(f"{p}: unknown export kind {kind!r} (one of {', '.join(KINDS)})")
    w, h = size
    if w < 16 or h < 16:
        raise ExportError(f"{p}: frame size {w}x{h} is too small (16x16 at least)")
    if kind == "mp4":
        if p.suffix.lower() != ".mp4":
            raise ExportError(f"{p}: a video export needs a name ending in .mp4")
        if w % 2 or h % 2:
            raise ExportError(f"{p}: H.264 needs an even frame size, got {w}x{h}")
    elif p.exists() and (not p.is_dir() or any(p.iterdir())):
        raise ExportError(f"{p}: exists and is not an empty folder; choose a new folder for the frames")
    if not p.parent.is_dir():
        raise ExportError(f"{p}: folder {p.parent} does not exist")
    return p


def export_sequence(window, seq: FapSequence, path: "str | os.PathLike[str]", kind: str, size: tuple[int, int],
                    progress=None, cancel=None) -> Path | None:
    """Render and write every frame; None when cancelled (nothing left behind)."""
    from muscles.render import render_sequence  # noqa: PLC0415

    target = check_target(path, kind, size)
    if kind == "png" and target.exists():
        target.rmdir()  # empty (checked): the renderer writes a fresh folder under this name
    done = render_sequence(seq, _SceneDeformer(window.scene), target, size=tuple(size),
                           resolver=_SceneResolver(window.scene), progress=progress, cancel=cancel)
    return target if done else None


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
        for box, v in zip((self.width_box, self.height_box), face_frame_size(window.face), strict=True):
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
        """Beside the source when that folder is writable; otherwise (a read-only sample, a mounted disc)
        the user's videos or pictures folder, or home."""
        name = Path(self.doc.source).stem if self.doc.source else self.doc.track.name
        folder = Path(self.doc.source).parent if self.doc.source else Path.cwd()
        if not os.access(folder, os.W_OK):
            folder = writable_folder(kind)
        return str(folder / (name + ("_frames" if kind == "png" else ".mp4")))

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
        except (ExportError, FbaError, OSError) as e:
            self.progress.close()
            self.note.setText(f"<span style='color:#b00'>{e}</span>")
            return None
        self.progress.close()
        if out is None:
            self.note.setText("export cancelled: nothing was written")
            return None
        self.result_path = out
        done = f"exported {n} frames to {out}"
        self.note.setText(done)
        self.window_.statusBar().showMessage(done, 15000)  # the dialog closes: the window says it is done
        self.accept()
        return out
