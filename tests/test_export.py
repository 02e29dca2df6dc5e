"""Export video and PNG frames: the right number of frames at the chosen size, and a cancelled export
leaves no broken file (or partial file) behind."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from editor.sequence.export import ExportError, check_target  # noqa: E402
from tests.test_sequence_window import make_window  # noqa: E402

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    return make_window(qtbot, tmp_path / "home", monkeypatch)


def count_video_frames(path) -> tuple[int, tuple[int, int]]:
    import imageio.v2 as imageio

    r = imageio.get_reader(path, format="FFMPEG")
    try:
        n = sum(1 for _ in r)
        w, h = r.get_meta_data()["size"]
    finally:
        r.close()
    return n, (w, h)


def _keys(window, n=12):
    tl = window.sequence.timeline
    window.edit("fap:3", 0)
    tl.record_key()
    tl.frame_spin.setValue(n - 1)
    window.edit("fap:3", 800)
    tl.record_key()
    window.sequence.doc.track.length = n
    window.sequence.doc.touch()


def test_export_video_has_the_right_number_of_frames(window, tmp_path, qtbot):
    from editor.sequence.export import ExportDialog

    _keys(window, 12)
    dlg = ExportDialog(window, window.sequence.doc)
    qtbot.addWidget(dlg)
    dlg.width_box.setValue(320)
    dlg.height_box.setValue(240)
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "anim.mp4"
    dlg.path_edit.setText(str(out))
    dlg.export_button.click()
    assert dlg.result_path == out and out.exists()
    assert count_video_frames(out) == (12, (320, 240))
    assert [p.name for p in out.parent.iterdir()] == ["anim.mp4"]  # no partial file left over


def test_export_png_frames_move_the_face(window, tmp_path, qtbot):
    import imageio.v2 as imageio

    from editor.sequence.export import export_sequence

    _keys(window, 6)
    out = tmp_path / "frames"
    done = export_sequence(window, window.sequence.doc.sequence(), out, "png", (160, 120))
    files = sorted(p.name for p in out.iterdir())
    assert done == out and files == [f"frame_{i:05d}.png" for i in range(6)]
    first, last = imageio.imread(out / files[0]), imageio.imread(out / files[-1])
    assert first.shape == (120, 160, 3)
    assert first.std() > 0  # a face on the background, not a blank frame
    if window.scene.deformer is not None:  # with a rig, FAP 3 opens the jaw: the frames differ
        assert np.abs(first.astype(int) - last.astype(int)).sum() > 0


def test_cancelled_export_leaves_nothing_behind(window, tmp_path, qtbot):
    from editor.sequence.export import ExportDialog

    _keys(window, 20)
    dlg = ExportDialog(window, window.sequence.doc)
    qtbot.addWidget(dlg)
    dlg.width_box.setValue(160)
    dlg.height_box.setValue(120)
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "anim.mp4"
    dlg.path_edit.setText(str(out))
    dlg.cancel_after = 5  # press Cancel in the progress dialog after 5 frames
    dlg.export_button.click()
    assert dlg.result_path is None and "cancelled" in dlg.note.text()
    assert list(out.parent.iterdir()) == []


def test_unusable_targets_are_refused_before_rendering(tmp_path):
    with pytest.raises(ExportError, match="even frame size"):
        check_target(tmp_path / "a.mp4", "mp4", (161, 120))
    with pytest.raises(ExportError, match="needs a name ending in .mp4"):
        check_target(tmp_path / "a.avi", "mp4", (160, 120))
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(ExportError, match="full: exists and is not an empty folder"):
        check_target(tmp_path / "full", "png", (32, 32))
    with pytest.raises(ExportError, match="does not exist"):
        check_target(tmp_path / "no" / "a.mp4", "mp4", (32, 32))
    assert (tmp_path / "full" / "x").exists()  # a refused export touches nothing


def test_export_error_is_shown_in_the_dialog(window, tmp_path, qtbot):
    from editor.sequence.export import ExportDialog

    _keys(window, 4)
    dlg = ExportDialog(window, window.sequence.doc)
    qtbot.addWidget(dlg)
    dlg.width_box.setValue(161)
    dlg.path_edit.setText(str(tmp_path / "a.mp4"))
    dlg.export_button.click()
    assert dlg.result_path is None and "even frame size" in dlg.note.text()


def test_export_from_the_file_menu(window, tmp_path, qtbot, monkeypatch):
    from editor.sequence.export import ExportDialog

    _keys(window, 5)
    out = tmp_path / "menu_frames"

    def run(dlg):
        dlg.kind.setCurrentIndex(dlg.kind.findData("png"))
        dlg.width_box.setValue(64)
        dlg.height_box.setValue(48)
        dlg.path_edit.setText(str(out))
        dlg.export_button.click()
        return dlg.result()

    monkeypatch.setattr(ExportDialog, "exec", run)
    window.sequence.actions["export"].trigger()
    assert window.sequence.last_export == out
    assert len(list(out.glob("frame_*.png"))) == 5
