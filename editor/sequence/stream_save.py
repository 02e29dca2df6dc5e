"""The save-as-bitstream dialog: coding mode, fap_quant, intra period and start codes, with the
resulting size, kbit/s and max/RMS error against the unquantised sequence shown *before* saving.

The preview is recomputed whenever an option changes (encoding a few hundred frames takes well under
a second); Save writes exactly the previewed bytes, atomically.
"""

from __future__ import annotations

import os

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QLabel,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from codec.atomic import atomic_write
from codec.errors import FbaError
from codec.sequence import FapSequence
from editor.sequence.stream_model import MODES, EncodeOptions, EncodePreview, encode_preview


class SaveBitstreamDialog(QDialog):
    def __init__(self, seq: FapSequence, path: "str | os.PathLike[str] | None" = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Save as MPEG-4 FBA bitstream")
        self.seq = seq
        self.path = path
        self.preview: EncodePreview | None = None
        self.mode = QComboBox()
        self.mode.addItems(list(MODES))
        self.quant = QSpinBox()
        self.quant.setRange(0, 31)
        self.quant.setValue(1)
        self.quant.setToolTip("fap_quant: 0 codes the values exactly; larger steps cost fewer bits")
        self.intra = QSpinBox()
        self.intra.setRange(0, 10000)
        self.intra.setValue(25)
        self.intra.setSuffix(" frames")
        self.intra.setSpecialValueText("as the codec needs")  # 0: no forced period
        self.intra.setToolTip("an I-plane at least every this many frames (random access, error recovery)")
        self.start_codes = QCheckBox("plane start code before every frame")
        self.result = QLabel()
        self.result.setWordWrap(True)
        self.result.setMinimumWidth(360)
        form = QFormLayout()
        form.addRow("coding mode", self.mode)
        form.addRow("fap_quant", self.quant)
        form.addRow("intra period", self.intra)
        form.addRow("start codes", self.start_codes)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Save | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        lay = QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(self.result)
        lay.addWidget(self.buttons)
        self.mode.currentIndexChanged.connect(self.update_preview)
        self.quant.valueChanged.connect(self.update_preview)
        self.intra.valueChanged.connect(self.update_preview)
        self.start_codes.toggled.connect(self.update_preview)
        self.update_preview()

    def options(self) -> EncodeOptions:
        return EncodeOptions(self.mode.currentText(), self.quant.value(), self.intra.value() or None,
                             self.start_codes.isChecked())

    def update_preview(self) -> None:
        save = self.buttons.button(QDialogButtonBox.StandardButton.Save)
        try:
            self.preview = encode_preview(self.seq, self.options())
        except (FbaError, ValueError, ImportError, TypeError) as e:  # TypeError: a codec mode's API mismatch
            self.preview = None
            self.result.setText(f"<span style='color:#b00'>cannot encode with these options: {e}</span>")
            save.setEnabled(False)
            return
        p = self.preview
        bound = float(p.bound[2:][self.seq.mask.any(axis=0)[2:]].max(initial=0.0))
        text = (
            f"<b>{p.n_bytes} bytes</b> ({len(self.seq)} frames), <b>{p.kbps:.2f} kbit/s</b><br>"
            f"error against the unquantised sequence: max <b>{p.max_error:g}</b> FAPU, "
            f"RMS <b>{p.rms_error:.3f}</b> FAPU"
        )
        if p.worst:
            text += f"<br>largest at {p.worst}"
        if p.options.mode == "predictive":
            text += f"<br>half a quantiser step (largest over the sent FAPs): {bound:g} FAPU"
        if p.options.mode != "predictive":
            text += ("<br><b>Note:</b> DCT-mode streams decode only with FBA Studio; other MPEG-4 FBA "
                     "players read predictive streams. Choose predictive for a stream to share."
                     if p.options.mode == "dct" else
                     "<br><b>Note:</b> auto may choose DCT mode, which decodes only with FBA Studio; choose "
                     "predictive for a stream to share.")
        self.result.setText(text)
        save.setEnabled(True)

    def save_to(self, path: "str | os.PathLike[str]") -> EncodePreview:
        """Write the previewed stream to ``path`` (atomically) and return the preview."""
        if self.preview is None:
            raise FbaError("nothing to save: the options above cannot be encoded")
        atomic_write(path, self.preview.data)
        return self.preview
