"""Streams as sequences (issue 14): key reduction, Open Recent for streams, what a saved stream holds."""

from __future__ import annotations

import numpy as np
import pytest

from codec.fapfile import read_fap, write_fap
from codec.faps import fap
from muscles.keyframes import KeyTrack, reduce_keys

JAW = fap("open_jaw").index
BROW = fap("raise_l_i_eyebrow").index


def three_keys() -> KeyTrack:
    t = KeyTrack(51, 25)
    v = np.zeros(68, np.int64)
    t.record(0, v)
    v[JAW], v[BROW] = 400, -100
    t.record(25, v)
    v[JAW] = 100
    t.record(50, v)
    return t


def test_a_fap_round_trip_of_three_keys_comes_back_as_three(tmp_path):
    t = three_keys()
    write_fap(t.to_sequence(), tmp_path / "a.fap")
    dense = KeyTrack.from_sequence(read_fap(tmp_path / "a.fap"))
    assert len(dense) == 51
    r = reduce_keys(dense)
    assert r.frames == [0, 25, 50]
    assert np.array_equal(r.to_sequence().held().values, t.to_sequence().held().values)


def test_reduction_keeps_every_frame_within_the_tolerance(xface_dir):
    dense = KeyTrack.from_sequence(read_fap(xface_dir / "joy.fap"))
    want = dense.to_sequence().held().values.astype(float)
    spread = np.ptp(want, axis=0)
    for tol in (1.0, 4.0):
        r = reduce_keys(dense, tol)
        got = r.to_sequence().held().values
        assert len(r) < len(dense)
        assert (np.abs(got - want) <= np.maximum(tol, 0.02 * spread) + 1e-9).all()


def test_reduction_keeps_a_change_of_viseme():
    t = KeyTrack(40, 25)
    v = np.zeros(68, np.int64)
    for f in range(40):
        t.record(f, v, viseme=[3 if f < 17 else 5, 0, 63, 0])
    r = reduce_keys(t)
    seq, want = r.to_sequence(), t.to_sequence()
    assert np.array_equal(seq.viseme, want.viseme) and len(r) <= 4


pytest.importorskip("pyvistaqt")


@pytest.mark.gui
def test_an_opened_stream_reduces_in_one_undo_step_and_is_in_open_recent(qtbot, tmp_path, monkeypatch):
    from tests.test_sequence_window import make_window

    w = make_window(qtbot, tmp_path, monkeypatch)
    write_fap(three_keys().to_sequence(), tmp_path / "three.fap")
    assert w.open_file(tmp_path / "three.fap")
    s = w.sequence
    assert s.is_dense() and len(s.doc.track) == 51
    assert s.reduce_keys() == 3 and s.doc.track.frames == [0, 25, 50]
    assert [a.toolTip() for a in w.recent_menu.actions()] == [str((tmp_path / "three.fap").resolve())]
    w.undo_stack.undo()
    assert len(s.doc.track) == 51
    w.undo_stack.redo()
    assert "three.fap" in w.windowTitle() and "*" in w.windowTitle()
    assert s.save_fap(tmp_path / "out.fap")
    assert "animation: out.fap" in w.windowTitle() and "*" not in w.windowTitle() and not w.is_modified()
    assert "frames only" in w.statusBar().currentMessage()
    w.edit("fap:3", 120)
    assert w.is_modified()
    assert "saved in out.fap" in s.unsaved_note()


@pytest.mark.gui
def test_edit_reduce_keys_dialog_counts_live_and_applies_the_chosen_tolerance(qtbot, tmp_path, monkeypatch):
    """Edit ▸ Reduce keys… (issue 14, item 12): a tolerance the user picks, the count before committing."""
    from PySide6.QtWidgets import QDialog

    from tests.test_sequence_window import make_window

    w = make_window(qtbot, tmp_path, monkeypatch)
    noisy = three_keys().to_sequence()
    noisy.values[1::2, JAW] += 3  # open_jaw jitters by 3 FAPU every other frame
    write_fap(noisy, tmp_path / "noisy.fap")
    assert w.open_file(tmp_path / "noisy.fap")
    s = w.sequence
    dense = len(s.doc.track)
    w.actions["reduce_keys"].trigger()
    box = s.reduce_dialog
    qtbot.waitUntil(box.isVisible)
    strict, loose = len(reduce_keys(s.doc.track, 1.0, 0.0)), len(reduce_keys(s.doc.track, 5.0, 0.0))
    assert loose < strict <= dense
    box.relative.setValue(0.0)
    box.tolerance.setValue(5.0)
    qtbot.waitUntil(lambda: box.kept == loose)  # recounted once the user pauses
    assert f"{dense} → {loose}" in box.count.text() and box.ok.isEnabled()
    box.done(QDialog.DialogCode.Accepted)
    assert len(s.doc.track) == loose
    assert "within 5 FAPU or 0% of each channel's spread" in w.statusBar().currentMessage()
    w.undo_stack.undo()
    assert len(s.doc.track) == dense
    # nothing left to remove: the dialog says so and cannot be confirmed
    s.reduce_keys(1.0, 0.0)
    w.actions["reduce_keys"].trigger()
    box = s.reduce_dialog
    box.relative.setValue(0.0)
    box.update_count()
    assert "nothing to remove" in box.count.text() and not box.ok.isEnabled()
    box.reject()
