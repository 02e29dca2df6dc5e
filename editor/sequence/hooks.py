"""Plugs the sequence part of the editor into the main window: the timeline and stream info docks, the
File menu actions (open .fap/.fba, save as .fap, save as bitstream, export video/PNG), drag-and-drop,
autosave with crash recovery, and the sequence's place in the project file.

``MainWindow.__init__`` calls :func:`install` last. The window's seams used here: ``menus``,
``actions``, ``undo_stack``, ``pose`` (``set_frame``), ``project.extras``, ``file_openers``,
``open_project``, ``maybe_discard``, ``is_modified``, ``error``, ``set_scene`` and ``editor.scene``.
The controller is kept as ``window.sequence``.

Why one module of some 550 lines: it is the one place where the sequence part meets the window (docks,
menus, openers, autosave); its models and widgets live in the sibling modules.
"""

from __future__ import annotations

import dataclasses
import os
from datetime import datetime
from pathlib import Path

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtWidgets import QApplication, QDialog, QFileDialog, QMessageBox

from codec.errors import FbaError
from codec.fapfile import write_fap
from codec.files import load_sequence
from editor.sequence.autosave import ANSWER_ENV, Autosaver, Recovery, RecoveryError, RecoveryStore
from editor.sequence.commands import push
from editor.sequence.model import EXTRAS_KEY, ReplaceTrack, SequenceDocument
from editor.sequence.reduce_dialog import DEFAULT_RELATIVE, DEFAULT_TOLERANCE, ReduceKeysDialog
from editor.sequence.stream_info import StreamInfoDock, StreamInfoWidget
from editor.sequence.stream_model import EncodeOptions, EncodePreview, encode_preview, have_bitstream, summarize
from editor.sequence.timeline import TimelineDock, TimelineWidget
from muscles.keyframes import KeyframeError, KeyTrack, reduce_keys

SEQUENCE_SUFFIXES = (".fap", ".fba")
#: a stream opened with at least this many keys, one at every frame, is offered key reduction
DENSE_KEYS = 12
#: what a saved stream holds, and what only the project keeps (said where streams are saved)
STREAM_HOLDS = ("a stream holds the animation's frames only (FAP values at every frame); the keys, their "
                "interpolation, the face, the tuned rig and the pose library are kept only in the project")
#: in a recovery file's project extras: the rig file a tuned (unsaved) rig was loaded from
RIG_ORIGIN_KEY = "recovery.rig_origin"
BITSTREAM_MAGIC = b"\x00\x00\x01\xba"


class SequenceController(QObject):
    def __init__(self, window) -> None:
        super().__init__(window)
        self.window = window
        self.doc = SequenceDocument()
        self.timeline = TimelineWidget(self.doc, window.undo_stack, self.pose_source, self.frame_sink)
        self.timeline_dock = TimelineDock(self.timeline, window)
        window.addDockWidget(Qt.DockWidgetArea.BottomDockWidgetArea, self.timeline_dock)
        self.stream_panel = StreamInfoWidget()
        self.stream_dock = StreamInfoDock(self.stream_panel, window)
        window.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.stream_dock)
        if hasattr(window, "docks"):
            window.docks["Timeline"] = self.timeline_dock
            window.docks["Stream info"] = self.stream_dock
        window.menus["View"].addAction(self.timeline_dock.toggleViewAction())
        window.menus["View"].addAction(self.stream_dock.toggleViewAction())
        self.timeline.message.connect(lambda text: window.statusBar().showMessage(text, 8000))
        self._build_actions()
        for s in SEQUENCE_SUFFIXES:
            window.file_openers[s] = self.open_sequence
        self._wrap_open_project()
        window.setAcceptDrops(True)
        window.installEventFilter(self)
        self.store = RecoveryStore()
        self.autosaver = Autosaver(self.store, self.snapshot, parent=self)
        window.undo_stack.cleanChanged.connect(self._on_clean_changed)
        app = QApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(self.shutdown)
        self.autosaver.start()
        # the pose-differs marker and auto-key
        window.pose.changed.connect(self._on_pose_changed)
        self._index = window.undo_stack.index()
        window.undo_stack.indexChanged.connect(self._on_index)
        if hasattr(window, "drags"):
            window.drags.stopped.append(lambda _key: self._autokey_soon())
        self.last_export = None
        self.damage: list[str] = []  # what the decoder lost in the stream last opened
        self.load_from_project()
        QTimer.singleShot(0, self.offer_recovery)

    # ---------------------------------------------------------------- seams with the window
    def pose_source(self):
        p = self.window.pose
        return p.values.copy(), p.viseme.copy(), p.expression.copy()

    def frame_sink(self, values, viseme, expression) -> None:
        self.window.pose.set_frame(values, viseme, expression)

    def _sync_extras(self) -> None:
        """Put the sequence into the project's extras (just before the project is written: serialising a
        long stream on every edit would make curve drags sluggish)."""
        if len(self.doc.track) or EXTRAS_KEY in self.window.project.extras:
            self.window.project.extras[EXTRAS_KEY] = self.doc.to_dict()

    def load_from_project(self) -> None:
        """Take the sequence from the window's project (after a project was opened or recovered)."""
        data = self.window.project.extras.get(EXTRAS_KEY)
        if data is None:
            if len(self.doc.track):
                self.doc.replace(KeyTrack(100))
            return
        try:
            loaded = SequenceDocument.from_dict(data, f"{self.window.project.title}: extras.{EXTRAS_KEY}")
        except KeyframeError as e:
            self.window.error(str(e))
            return
        self.doc.replace(loaded.track, loaded.source)
        self.doc.select_faps(loaded.selected_faps)
        self.doc.set_playhead(loaded.playhead)

    def _wrap_open_project(self) -> None:
        w = self.window
        original = w.open_project

        def open_project(path) -> bool:
            ok = original(path)
            if ok:
                self.timeline.set_playing(False)
                self.saved_to = (None, None)
                self.load_from_project()
                w.undo_stack.clear()
                w.undo_stack.setClean()
            return ok

        w.open_project = open_project  # the dialog and the recent menu look it up on the instance
        original_save = w.save_project_to

        def save_project_to(path) -> bool:
            self._sync_extras()
            return original_save(path)

        w.save_project_to = save_project_to  # save and save-as call it through the instance
        for suffix, opener in list(w.file_openers.items()):
            if getattr(opener, "__func__", None) is type(w).open_project:
                w.file_openers[suffix] = open_project

    def _build_actions(self) -> None:
        w = self.window
        file_menu = w.menus["File"]
        before = getattr(w, "actions", {}).get("quit")
        acts = {}
        specs = (
            ("open_sequence", "Open &sequence (.fap, .fba)…", self.open_sequence_dialog, "Ctrl+Shift+O"),
            ("save_fap", "Save sequence as .&fap…", self.save_fap_dialog, None),
            ("save_bitstream", "Save sequence as &bitstream (.fba)…", self.save_bitstream_dialog, "Ctrl+Shift+B"),
            ("export", "&Export video / PNG frames…", self.export_dialog, "Ctrl+E"),
        )
        for key, text, slot, shortcut in specs:
            act = w.add_action("File", text, slot, shortcut) if hasattr(w, "add_action") else file_menu.addAction(text)
            if before is not None:
                file_menu.removeAction(act)
                file_menu.insertAction(before, act)
            acts[key] = act
        if before is not None:
            file_menu.insertSeparator(before)
        edit_menu, view_menu = w.menus["Edit"], w.menus["View"]
        edit_menu.addSeparator()
        for key, menu, text, slot, shortcut in (
            ("record_key", edit_menu, "Record &key at the playhead", self.timeline.record_key, "Ctrl+K"),
            ("delete_keys", edit_menu, "Delete selected keys", self.timeline.delete_selected, "Ctrl+Shift+K"),
            ("reduce_keys", edit_menu, "&Reduce keys…", self.reduce_keys_dialog, "Ctrl+Alt+K"),
            ("play", view_menu, "&Play / pause", self.toggle_play, "Ctrl+Space"),
        ):
            act = menu.addAction(text)
            act.setShortcut(shortcut)
            act.triggered.connect(slot)
            acts[key] = act
        self.actions = acts
        if hasattr(w, "actions"):
            w.actions.update(acts)

    # ---------------------------------------------------------------- pose differs, auto-key
    def _on_pose_changed(self) -> None:
        if not self.timeline.playing:
            self.timeline.update_differs()

    def _on_index(self, index: int) -> None:
        """A pose edit just pushed (at the top of the stack: not a redo) is keyed when Auto-key is on; a
        slider drag is keyed once, when it ends."""
        from editor.commands import PoseCommand  # noqa: PLC0415

        prev, self._index = self._index, index
        try:
            stack = self.window.undo_stack
            if index < prev or index != stack.count() or index == 0:
                return
            top = stack.command(index - 1)
        except RuntimeError:  # the window is being torn down (its stack clears as it goes)
            return
        if isinstance(top, PoseCommand) and not getattr(self.window.drags, "active", None):
            self._autokey_soon()

    def _autokey_soon(self) -> None:
        if self.timeline.autokey_box.isChecked():
            QTimer.singleShot(0, self._autokey)  # not inside the undo stack's own push

    def _autokey(self) -> None:
        tl = self.timeline
        if tl.autokey_box.isChecked() and (tl.pose_differs() or not len(self.doc.track)):
            self.timeline.record_key()
            self.timeline.update_differs()

    def toggle_play(self) -> None:
        self.timeline.set_playing(not self.timeline.playing)

    # ---------------------------------------------------------------- open and save
    def open_sequence_dialog(self) -> None:
        if not self.window.maybe_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self.window, "Open FAP sequence", "",
                                              "FAP sequences (*.fap *.fba);;All files (*)")
        if path:
            self.open_sequence(path)

    def open_sequence(self, path: "str | os.PathLike[str]") -> bool:
        """Open a .fap text file or an .fba bitstream (by content) as the animation."""
        try:
            head = Path(path).read_bytes()
            seq, self.damage = self._read(path, head)
        except (FbaError, OSError, ImportError) as e:
            self.window.error(f"{path}: {e}" if str(path) not in str(e) else str(e))
            return False
        self.timeline.set_playing(False)
        stream = head if head[:4] == BITSTREAM_MAGIC else None
        self.doc.replace(KeyTrack.from_sequence(seq), source=str(path), stream=stream)
        self.window.undo_stack.clear()
        self.saved_to = (str(path), self.doc.revision)
        self.show_stream_info(title=Path(path).name)
        self.window.add_recent(str(path))
        self.window.statusBar().showMessage(
            f"opened {path}: {len(seq)} frames at {float(seq.fps):g} fps", 8000)
        self.window._update_title()
        if self.damage:
            self.report_damage(path, len(seq))
        else:
            self.offer_reduction()
        return True

    def _read(self, path, data: bytes):
        """The sequence and what was lost: a damaged bitstream opens with its good frames (the decoder's
        resync skips to the next I-plane start code), and says where it lost what."""
        if data[:4] != BITSTREAM_MAGIC:
            return load_sequence(str(path)), []
        from codec.bitstream import decode_full  # noqa: PLC0415

        result = decode_full(data, resync=True)
        seq = result.sequence
        seq.name = Path(path).name
        if not len(seq):
            detail = "; ".join(str(e) for e in result.events) or "no frames"
            raise FbaError(f"{path}: no frame could be decoded ({detail})")
        lost = [getattr(e, "frames_lost", None) for e in result.events]
        notes = [str(e) for e in result.events]
        if result.events and all(n is not None for n in lost):
            notes.insert(0, f"{sum(lost)} frame(s) lost in {len(lost)} place(s)")
        return seq, notes

    def report_damage(self, path, n_frames: int) -> None:
        w = self.window
        text = (f"{Path(path).name} is damaged: opened its {n_frames} good frames. What was lost: "
                + "; ".join(self.damage))
        self.stream_panel.info.setText(f"<b>{Path(path).name}</b> (damaged)<br>" + "<br>".join(self.damage)
                                       + "<br>" + self.stream_panel.info.text())
        w.statusBar().showMessage(text, 20000)
        if getattr(w, "prompt_unsaved", False):
            box = QMessageBox(QMessageBox.Icon.Warning, "Damaged stream", text, QMessageBox.StandardButton.Ok, w)
            self.damage_box = box
            box.open()

    # ---------------------------------------------------------------- key reduction
    def is_dense(self) -> bool:
        t = self.doc.track
        return len(t) >= DENSE_KEYS and len(t) == t.length

    def reduce_keys(self, tolerance: float = DEFAULT_TOLERANCE, relative: float = DEFAULT_RELATIVE) -> int:
        """Keep only the keys the curves need within ``tolerance`` FAPU or ``relative`` of each channel's
        spread (one undo step); returns the count."""
        before = len(self.doc.track)
        reduced = reduce_keys(self.doc.track, tolerance, relative)
        if len(reduced) < before:
            push(self.window.undo_stack, ReplaceTrack(self.doc, reduced, f"reduce {before} keys to {len(reduced)}"))
        self.window.statusBar().showMessage(f"{before} keys reduced to {len(reduced)} (within {tolerance:g} FAPU "
                                            f"or {100 * relative:g}% of each channel's spread)", 8000)
        return len(reduced)

    def reduce_keys_dialog(self) -> None:
        """Edit ▸ Reduce keys…: the tolerances chosen in a dialog with a live count (`ReduceKeysDialog`)."""
        if self.timeline.playing:
            self.timeline.set_playing(False)
        box = ReduceKeysDialog(self.doc.track, self.window)
        box.accepted.connect(lambda: self.reduce_keys(*box.values()))
        self.reduce_dialog = box
        box.open()

    def offer_reduction(self) -> None:
        """A stream opens with a key at every frame; offer the fewer keys a hand-made animation would have
        (scripts and tests, with ``prompt_unsaved`` off, are not asked: they call ``reduce_keys``)."""
        if not self.is_dense() or not getattr(self.window, "prompt_unsaved", False):
            return
        n = len(reduce_keys(self.doc.track))
        if n >= len(self.doc.track):
            return
        box = QMessageBox(QMessageBox.Icon.Question, "Reduce keys?",
                          f"{Path(self.doc.source or 'The stream').name} has a key at every frame "
                          f"({len(self.doc.track)}). Keep only the {n} keys its curves need (within 1 FAPU or "
                          "2% of each FAP's spread)? Undo brings every frame back.",
                          QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No, self.window)
        box.button(QMessageBox.StandardButton.Yes).setText(f"Reduce to {n} keys")
        box.button(QMessageBox.StandardButton.No).setText("Keep every frame")
        other = box.addButton("Other tolerance…", QMessageBox.ButtonRole.ActionRole)
        other.clicked.connect(self.reduce_keys_dialog)
        box.finished.connect(lambda r: r == QMessageBox.StandardButton.Yes and self.reduce_keys())
        self.reduction_box = box
        box.open()

    # ---------------------------------------------------------------- what is saved where
    def stream_saved(self, path) -> None:
        """The animation was written to a stream: the title and the quit prompt say so. With no project and
        no tuned rig the stream is the document (as a text editor's file is), so it counts as saved."""
        self.saved_to = (str(path), self.doc.revision)
        w = self.window
        w.add_recent(str(path))
        if w.project.path is None and not w.rig_modified:
            w.undo_stack.setClean()
        w._update_title()

    def title_note(self) -> str:
        path, rev = getattr(self, "saved_to", (None, None))
        if path is None or self.window.project.path is not None:
            return ""
        changed = "" if rev == self.doc.revision else ", changed since"
        return f" (animation: {Path(path).name}{changed})"

    def unsaved_note(self) -> str:
        path, rev = getattr(self, "saved_to", (None, None))
        if path is not None and rev == self.doc.revision:
            return (f" The animation's frames are saved in {Path(path).name}; its keys, the pose and the muscle "
                    "tuning are kept only in a project.")
        return ""

    def save_fap_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self.window, "Save sequence as .fap", self._suggest(".fap"),
                                              "FAP text (*.fap)")
        if path:
            self.save_fap(path if path.endswith(".fap") else path + ".fap")

    def save_fap(self, path: "str | os.PathLike[str]") -> bool:
        try:
            write_fap(self.doc.sequence(), path)
        except OSError as e:
            self.window.error(f"cannot save {path}: {e.strerror}")
            return False
        self.stream_saved(path)
        self.window.statusBar().showMessage(f"saved {path}: {len(self.doc.sequence())} frames; {STREAM_HOLDS}",
                                            10000)
        return True

    def _suggest(self, suffix: str) -> str:
        src = self.doc.source
        return str(Path(src).with_suffix(suffix)) if src else f"{self.doc.track.name}{suffix}"

    def make_save_dialog(self):
        from editor.sequence.stream_save import SaveBitstreamDialog  # noqa: PLC0415

        return SaveBitstreamDialog(self.doc.sequence(), parent=self.window)

    def save_bitstream_dialog(self) -> None:
        if not have_bitstream():
            self.window.error("saving as a bitstream needs the FBA codec (codec.bitstream), which is not installed")
            return
        dlg = self.make_save_dialog()
        if dlg.exec() != QDialog.DialogCode.Accepted or dlg.preview is None:
            return
        path, _ = QFileDialog.getSaveFileName(self.window, "Save as bitstream", self._suggest(".fba"),
                                              "FBA bitstream (*.fba)")
        if path:
            self.save_bitstream(path if path.endswith(".fba") else path + ".fba", preview=dlg.preview)

    def save_bitstream(self, path: "str | os.PathLike[str]", options: EncodeOptions | None = None,
                       preview: EncodePreview | None = None) -> EncodePreview | None:
        """Encode (or take the dialog's preview) and write atomically; the stream info panel follows."""
        from codec.atomic import atomic_write  # noqa: PLC0415

        try:
            p = preview or encode_preview(self.doc.sequence(), options or EncodeOptions())
            atomic_write(path, p.data)
        except (FbaError, ValueError, ImportError) as e:
            self.window.error(f"cannot save {path}: {e}")
            return None
        except OSError as e:
            self.window.error(f"cannot save {path}: {e.strerror}")
            return None
        self.doc.stream = p.data
        self.show_stream_info(title=Path(path).name)
        self.stream_saved(path)
        self.window.statusBar().showMessage(f"saved {path}: {p.summary()}; {STREAM_HOLDS}", 10000)
        return p

    def show_stream_info(self, title: str = "") -> None:
        if self.doc.stream is None:
            seq = self.doc.sequence()
            self.stream_panel.show_summary(None, f"{title or self.doc.track.name}: a text sequence, "
                                           f"{len(seq)} frames at {float(seq.fps):g} fps (no bitstream yet: "
                                           "File > Save sequence as bitstream)")
            return
        try:
            s = summarize(self.doc.stream)
        except (FbaError, ImportError) as e:
            self.stream_panel.show_summary(None, f"{title}: {e}")
            return
        self.stream_panel.show_summary(s, title)

    # ---------------------------------------------------------------- export
    def export_dialog(self) -> None:
        from editor.sequence.export import ExportDialog  # noqa: PLC0415

        dlg = ExportDialog(self.window, self.doc, parent=self.window)
        dlg.exec()
        self.last_export = dlg.result_path

    # ---------------------------------------------------------------- drag and drop, close
    def eventFilter(self, obj, ev) -> bool:  # noqa: N802 (Qt's name)
        if obj is self.window:
            t = ev.type()
            if t in (QEvent.Type.DragEnter, QEvent.Type.DragMove):
                if self._dropped_paths(ev):
                    ev.acceptProposedAction()
                    return True
            elif t == QEvent.Type.Drop:
                paths = self._dropped_paths(ev)
                if paths:
                    ev.acceptProposedAction()
                    QTimer.singleShot(0, lambda: self.open_dropped(paths[0]))
                    return True
            elif t == QEvent.Type.Close:
                QTimer.singleShot(0, self._after_close)
        return False

    def _dropped_paths(self, ev) -> list[str]:
        md = ev.mimeData()
        if not md.hasUrls():
            return []
        known = tuple(self.window.file_openers)
        return [u.toLocalFile() for u in md.urls() if u.isLocalFile() and u.toLocalFile().lower().endswith(known)]

    def open_dropped(self, path: str) -> bool:
        if not self.window.maybe_discard():
            return False
        return self.window.open_file(path)

    def _after_close(self) -> None:
        if not self.window.isVisible():
            self.shutdown()

    def shutdown(self) -> None:
        """A clean end: stop playback and autosave, remove this process's recovery file."""
        self.timeline.set_playing(False)
        self.autosaver.stop()
        self.autosaver.clear()

    # ---------------------------------------------------------------- autosave and recovery
    def snapshot(self):
        """The project as it would be saved now (None when there is nothing unsaved)."""
        w = self.window
        if not w.is_modified():
            return None
        project = w.project

        def absolute(p):
            if p is None or os.path.isabs(p) or project.path is None:
                return p
            return str(Path(project.path).parent / p)

        extras = dict(project.extras)
        extras[EXTRAS_KEY] = self.doc.to_dict()
        rig = absolute(project.rig)
        if getattr(w, "rig_modified", False) and w.rig is not None:
            # a tuned rig lives only in memory: it goes beside the recovery file, and the recovery names
            # the rig file it came from, so saving the recovered project still writes the tuned rig
            extras[RIG_ORIGIN_KEY] = rig
            rig = str(self.store.write_rig(w.rig))
        copy = dataclasses.replace(project, face=absolute(project.face), rig=rig,
                                   library=absolute(project.library), pose=w.pose.state(), extras=extras, path=None)
        return copy.to_json(), (str(project.path) if project.path else None)

    def _on_clean_changed(self, clean: bool) -> None:
        if clean:
            self.autosaver.clear()

    def offer_recovery(self) -> None:
        orphans, problems = self.store.orphans()
        for p in problems:
            self.window.statusBar().showMessage(f"recovery file not usable: {p}", 10000)
        if not orphans:
            return
        r = orphans[0]
        answer = os.environ.get(ANSWER_ENV, "").strip().lower()
        if answer in ("yes", "1", "true"):
            self.recover(r)
            return
        if answer in ("no", "0", "false"):
            self.store.discard(r.path)
            return
        when = datetime.fromtimestamp(r.saved_at).strftime("%Y-%m-%d %H:%M:%S")
        name = Path(r.project_path).name if r.project_path else "an unsaved project"
        box = QMessageBox(QMessageBox.Icon.Question, "Recover unsaved work?",
                          f"FBA Studio did not close cleanly. Recover the work on {name} autosaved at {when}?",
                          QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.Discard
                          | QMessageBox.StandardButton.Cancel, self.window)
        box.button(QMessageBox.StandardButton.Yes).setText("Recover")
        box.button(QMessageBox.StandardButton.Cancel).setText("Ask again next time")
        self.recovery_box = box

        def done(result: int) -> None:
            if result == QMessageBox.StandardButton.Yes:
                self.recover(r)
            elif result == QMessageBox.StandardButton.Discard:
                self.store.discard(r.path)

        box.finished.connect(done)
        box.open()  # window-modal, does not block scripts and tests

    def recover(self, r: Recovery) -> bool:
        """Bring back an autosaved project: face, rig, pose and sequence; it stays marked unsaved."""
        from editor.project import ProjectError, project_from_json  # noqa: PLC0415
        from editor.scene import load_scene  # noqa: PLC0415

        w = self.window
        try:
            project = project_from_json(r.project, r.path)
            scene = load_scene(project.face, project.rig, project.library)
        except (ProjectError, RecoveryError, ValueError, OSError) as e:
            w.error(f"cannot recover {r.path}: {e}")
            return False
        project.path = Path(r.project_path) if r.project_path else None
        tuned = RIG_ORIGIN_KEY in project.extras
        if tuned:
            project.rig = project.extras.pop(RIG_ORIGIN_KEY)
        w.project = project
        w.undo_stack.clear()
        w.set_scene(scene)
        w.rig_modified = tuned  # set_scene clears it: the recovered tuning is still unsaved
        w.pose.restore(project.pose)
        self.load_from_project()
        w.undo_stack.resetClean()  # recovered work is unsaved work
        self.store.discard(r.path)
        self.autosaver.save_now()
        w.statusBar().showMessage(f"recovered unsaved work autosaved by process {r.pid}", 10000)
        return True


def install(window) -> SequenceController:
    """Called by MainWindow.__init__ last: adds the sequence part and returns its controller."""
    window.sequence = SequenceController(window)
    return window.sequence
