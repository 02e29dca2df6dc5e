"""Edits never vanish (issue 14): the pose-differs marker, auto-key, high-level keys that interpolate."""

from __future__ import annotations

import pytest

pytest.importorskip("pyvistaqt")

from codec.faps import fap  # noqa: E402
from tests.test_sequence_window import make_window  # noqa: E402

pytestmark = pytest.mark.gui
JAW = fap("open_jaw").index


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    return make_window(qtbot, tmp_path, monkeypatch)


def test_an_unkeyed_edit_is_marked_and_moving_away_says_it_is_dropped(window):
    tl = window.sequence.timeline
    tl.record_key()
    assert not tl.differs and tl.differs_label.text() == ""
    window.edit("fap:3", 300)
    assert tl.differs and "differs from the key" in tl.differs_label.text()
    tl.frame_spin.setValue(5)
    assert "not keyed" in tl.status_label.text() and not tl.differs
    window.edit("fap:3", 200)
    assert "pose not keyed" in tl.differs_label.text()  # between keys
    tl.record_key()
    assert not tl.differs and window.sequence.doc.track[5].values[JAW] == 200


def test_auto_key_records_each_edit_and_a_drag_once(window, qtbot):
    s = window.sequence
    tl = s.timeline
    tl.autokey_box.setChecked(True)
    window.edit("fap:3", 300)
    qtbot.waitUntil(lambda: 0 in s.doc.track)
    assert s.doc.track[0].values[JAW] == 300
    tl.frame_spin.setValue(10)
    window.drags.start("fap:3")
    for v in (50, 120, 480):
        window.edit("fap:3", v)
        qtbot.wait(5)
    assert 10 not in s.doc.track  # not while the slider is held
    window.drags.stop("fap:3")
    qtbot.waitUntil(lambda: 10 in s.doc.track)
    assert s.doc.track[10].values[JAW] == 480 and not tl.differs
    assert s.doc.frame(5)[0][JAW] == 390
    n = window.undo_stack.count()
    window.undo_stack.undo()  # the key
    window.undo_stack.undo()  # the drag
    window.undo_stack.redo()
    qtbot.wait(20)
    assert window.undo_stack.count() == n  # a redo is not keyed again


def test_the_curves_show_the_high_level_values(window):
    from editor.sequence.model import HIGH_LEVEL_CURVES

    s = window.sequence
    tl = s.timeline
    tl.record_key()
    tl.frame_spin.setValue(10)
    window.edit("viseme:select1", 3)  # blend 63 by the visible default
    tl.record_key()
    items = {tl.fap_list.item(r).text(): tl.fap_list.item(r) for r in range(tl.fap_list.count())}
    items["viseme blend"].setSelected(True)
    assert 101 in s.doc.selected_faps and HIGH_LEVEL_CURVES[101][0] == "viseme blend"
    line, pts = tl.curve_items[101]
    x, y = line.getData()
    assert y[0] == 0 and y[5] == 32 and y[10] == 63
