"""The save-as-bitstream dialog (preview before committing) and the stream info panel, driven through
their widgets; the figures are checked against an independent decode of the same bytes."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtWidgets import QDialogButtonBox

from codec.fapfile import read_fap
from codec.faps import QP
from editor.sequence.stream_model import (
    EncodeOptions,
    compare,
    encode_preview,
    have_bitstream,
    quantiser_bound,
    summarize,
)

pytestmark = [
    pytest.mark.gui,
    pytest.mark.skipif(not have_bitstream(), reason="codec.bitstream (CODEC engineer) not available yet"),
]


@pytest.fixture
def joy(xface_dir):
    return read_fap(xface_dir / "joy.fap")


def test_preview_error_is_measured_against_the_unquantised_sequence(joy):
    from codec.bitstream import decode

    p = encode_preview(joy, EncodeOptions(quant=2, intra_period=10))
    dec = decode(p.data)
    active = joy.mask.any(axis=0)
    active[:2] = False
    diff = np.abs(dec.held().values - joy.held().values)[:, active]
    assert p.max_error == diff.max() > 0
    assert p.rms_error == pytest.approx(np.sqrt(np.mean(diff.astype(float) ** 2)))
    assert np.all(diff <= quantiser_bound(2)[active])
    assert p.kbps == pytest.approx(len(p.data) * 8 / 1000 / (len(joy) / 25))
    assert p.worst.startswith("FAP ")


def test_compare_is_zero_for_identical_sequences_and_names_the_worst_place(joy):
    assert compare(joy, joy) == (0.0, 0.0, "")
    other = joy.copy()
    other.values[7, 2] += 9  # FAP 3, sent in every frame of joy.fap
    assert other.mask[7, 2]
    mx, _, worst = compare(joy, other)
    assert mx == 9 and worst == "FAP 3 open_jaw at frame 7"


def test_dialog_shows_size_rate_and_error_before_saving(qtbot, joy, tmp_path):
    from editor.sequence.stream_save import SaveBitstreamDialog

    dlg = SaveBitstreamDialog(joy)
    qtbot.addWidget(dlg)
    dlg.show()
    dlg.quant.setValue(8)
    p8 = dlg.preview
    assert p8 is not None and f"{p8.n_bytes} bytes" in dlg.result.text()
    assert f"{p8.kbps:.2f} kbit/s" in dlg.result.text() and f"max <b>{p8.max_error:g}</b>" in dlg.result.text()
    dlg.quant.setValue(1)
    p1 = dlg.preview
    assert p1.n_bytes > p8.n_bytes and p1.max_error < p8.max_error  # a finer quantiser: bigger, closer
    dlg.intra.setValue(5)
    assert dlg.preview.n_bytes > p1.n_bytes  # more I-planes cost more
    out = tmp_path / "joy.fba"
    saved = dlg.save_to(out)
    assert out.read_bytes() == saved.data == dlg.preview.data


def test_dialog_refuses_options_the_codec_cannot_code(qtbot, joy):
    from editor.sequence.stream_save import SaveBitstreamDialog

    dlg = SaveBitstreamDialog(joy)
    qtbot.addWidget(dlg)
    dlg.quant.setValue(0)  # joy.fap's eyeball rotations need more levels than fap_quant 0 allows
    assert dlg.preview is None
    assert "cannot encode" in dlg.result.text() and "frame" in dlg.result.text()
    assert not dlg.buttons.button(QDialogButtonBox.StandardButton.Save).isEnabled()


def test_stream_info_panel_shows_the_streams_figures(qtbot, joy):
    from codec.bitstream import decode_full
    from editor.sequence.stream_info import StreamInfoWidget

    data = encode_preview(joy, EncodeOptions(quant=4, intra_period=25)).data
    s = summarize(data)
    planes = decode_full(data, collect=True).planes
    coded = [p for p in planes if not getattr(p, "skipped", False)]
    assert s.frames == len(joy) == len(s.bits_per_frame)
    assert s.i_planes == sum(p.intra for p in coded) == int(s.intra.sum()) >= 5  # at least every 25 frames
    assert s.i_planes + s.p_planes + s.skipped == s.frames
    assert s.intra[0] and np.all(np.diff(np.nonzero(s.intra)[0]) <= 25)
    assert s.bits_per_frame.sum() <= len(data) * 8
    assert sum(s.group_kbps.values()) + s.other_kbps == pytest.approx(s.kbps)
    assert s.group_kbps["1 visemes and expressions"] == 0.0  # joy.fap sends no FAP 1/2
    assert s.group_kbps["2 jaw, chin, inner lowerlip, cornerlips, midlip"] > 0
    assert len(planes) == s.frames  # one entry per decoded frame, skipped ones included
    w = StreamInfoWidget()
    qtbot.addWidget(w)
    w.show_summary(s, "joy.fba")
    text = w.info.text()
    for piece in ("frames: 108", "25 fps", "predictive", "fap_quant: 4", f"{s.i_planes} / {s.p_planes}",
                  f"{s.kbps:.2f} kbit/s"):
        assert piece in text
    assert w.groups.rowCount() == 11
    assert len(w.i_bars.opts["x"]) == s.i_planes and len(w.bars.opts["x"]) == s.frames - s.i_planes


def test_quantiser_bound_is_half_the_step():
    assert np.array_equal(quantiser_bound(4), QP * 2)
    assert not quantiser_bound(0).any()


def test_dialog_modes_preview_and_the_panel_names_the_mode(qtbot, joy):
    from editor.sequence.stream_save import SaveBitstreamDialog

    dlg = SaveBitstreamDialog(joy)
    qtbot.addWidget(dlg)
    dlg.quant.setValue(4)
    sizes = {}
    for mode in ("predictive", "dct", "auto"):
        dlg.mode.setCurrentText(mode)
        if dlg.preview is None:  # a codec mode that cannot code this: the dialog says why
            assert "cannot encode" in dlg.result.text()
            continue
        sizes[mode] = dlg.preview.n_bytes
        expected = {"predictive": ("predictive",), "dct": ("dct", "mixed"), "auto": ("predictive", "dct", "mixed")}
        assert summarize(dlg.preview.data).mode in expected[mode]
        assert ("half a quantiser step" in dlg.result.text()) == (mode == "predictive")
    assert "predictive" in sizes
