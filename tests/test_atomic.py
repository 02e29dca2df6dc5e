"""Atomic writes: no temporary file left behind, and the ordinary file mode (not mkstemp's 0600)."""

import os
import stat

import pytest

from codec.atomic import atomic_write


def test_new_file_gets_the_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write(tmp_path / "a.txt", "hello")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").read_text() == "hello"
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_existing_file_keeps_its_mode(tmp_path):
    p = tmp_path / "b.bin"
    p.write_bytes(b"old")
    p.chmod(0o640)
    atomic_write(p, b"new")
    assert p.read_bytes() == b"new" and stat.S_IMODE(p.stat().st_mode) == 0o640


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    p = tmp_path / "c.txt"
    p.write_text("keep me")

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        atomic_write(p, "lost")
    assert p.read_text() == "keep me"
    assert [x.name for x in tmp_path.iterdir()] == ["c.txt"]


def test_atomic_output_gives_a_named_file_the_normal_mode(tmp_path):
    from codec.atomic import atomic_output

    old = os.umask(0o022)
    try:
        with atomic_output(tmp_path / "clip.mp4", suffix=".tmp.mp4") as tmp:
            assert tmp.parent == tmp_path and tmp.name.endswith(".tmp.mp4")
            tmp.write_bytes(b"video")  # what ffmpeg or VTK would do with the name
    finally:
        os.umask(old)
    p = tmp_path / "clip.mp4"
    assert p.read_bytes() == b"video" and stat.S_IMODE(p.stat().st_mode) == 0o644
    assert [q.name for q in tmp_path.iterdir()] == ["clip.mp4"]


def test_atomic_output_removes_its_temporary_on_ctrl_c(tmp_path):
    from codec.atomic import atomic_output

    with pytest.raises(KeyboardInterrupt):
        with atomic_output(tmp_path / "mesh.vtp") as tmp:
            tmp.write_bytes(b"half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_temp_folder_gets_a_plain_mkdir_mode(tmp_path):
    from codec.atomic import temp_folder

    old = os.umask(0o022)
    try:
        d = temp_folder(tmp_path / "frames")
    finally:
        os.umask(old)
    assert d.parent == tmp_path and d.name.startswith(".frames.") and stat.S_IMODE(d.stat().st_mode) == 0o755


def test_a_failure_names_the_target_not_the_temporary(tmp_path):
    from codec.atomic import atomic_output, temp_folder

    target = tmp_path / "missing" / "x.fba"
    with pytest.raises(FileNotFoundError) as e:
        atomic_write(target, b"1")
    assert e.value.filename == str(target) and ".tmp" not in str(e.value)
    with pytest.raises(FileNotFoundError) as e:
        with atomic_output(target):
            pass
    assert e.value.filename == str(target)
    with pytest.raises(FileNotFoundError) as e:
        temp_folder(tmp_path / "missing" / "frames")
    assert e.value.filename == str(tmp_path / "missing" / "frames")
