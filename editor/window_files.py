"""The main window's files: projects, faces, rigs, pose libraries, face import, recent files, unsaved work.

Why a mixin: the window's seams (``open_file``, ``save_project_to``, ``load_rig`` ...) stay methods of the
window, as scripts and tests use them, while this part of it reads on its own.
"""

from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtWidgets import (
    QFileDialog,
    QInputDialog,
    QMessageBox,
)

from codec.errors import FbaError
from editor.project import SUFFIX, ProjectError, load_project
from editor.scene import Scene, check_rig_fits, load_scene
from editor.user_library import PoseLibrary, PoseLibraryError, load_pose_library

APP_NAME = "FBA Studio"
MAX_RECENT = 8


class FileActions:
    """File handling of `MainWindow` (a mixin: it uses the window's project, scene, undo stack and menus)."""

    def is_modified(self) -> bool:
        return not self.undo_stack.isClean()

    def _update_title(self, *_args) -> None:
        seq = getattr(self, "sequence", None)
        note = seq.title_note() if seq is not None else ""
        self.setWindowTitle(f"{self.project.title}{note}{' *' if self.is_modified() else ''} — {APP_NAME}")

    def error(self, text: str) -> None:
        """Report a user error in a dialog (and the status bar), never a traceback."""
        self.statusBar().showMessage(text, 15000)
        QMessageBox.warning(self, APP_NAME, text)

    def save_project(self) -> bool:
        if self.project.path is None:
            return self.save_project_as()
        return self.save_project_to(self.project.path)

    def save_project_as(self) -> bool:
        path, _ = QFileDialog.getSaveFileName(self, "Save project", str(self.project.path or ""),
                                              f"FBA Studio project (*{SUFFIX})")
        if not path:
            return False
        if not path.endswith(SUFFIX):
            path += SUFFIX
        return self.save_project_to(path)

    def save_project_to(self, path: "str | os.PathLike[str]") -> bool:
        """Write the project; a rig tuned since it was last saved goes beside it as `<project>.rig.json`."""
        self.project.pose = self.pose.state()
        if self.rig_modified:
            rig_path = Path(path).with_suffix(".rig.json")
            if not self.save_rig(rig_path):
                return False
        try:
            self.project.save(path)
        except OSError as e:
            self.error(f"cannot save {path}: {e.strerror}")
            return False
        self.undo_stack.setClean()
        self.add_recent(str(path))
        self._update_title()
        seq = getattr(self, "sequence", None)
        keys = f", the animation ({len(seq.doc.track)} keys)" if seq is not None and len(seq.doc.track) else ""
        self.statusBar().showMessage(f"saved {path}: the face, the rig, the pose library, the pose{keys}", 8000)
        return True

    def open_file(self, path: "str | os.PathLike[str]") -> bool:
        """Open any file the editor knows by its suffix (`file_openers`)."""
        suffix = Path(path).suffix.lower()
        opener = self.file_openers.get(suffix)
        if opener is None:
            known = ", ".join(sorted(self.file_openers))
            self.error(f"{path}: cannot open {suffix or 'files without a suffix'} files (known: {known})")
            return False
        return bool(opener(path))

    def open_project_dialog(self) -> None:
        if not self.maybe_discard():
            return
        path, _ = QFileDialog.getOpenFileName(self, "Open project", "", f"FBA Studio project (*{SUFFIX})")
        if path:
            self.open_project(path)

    def open_project(self, path: "str | os.PathLike[str]") -> bool:
        """Load a project: its face, rig and library, then its pose. Errors go to a dialog."""
        try:
            project = load_project(path)
            scene = load_scene(project.face, project.rig)
            poses = load_pose_library(project.library) if project.library else PoseLibrary()
        except (ProjectError, PoseLibraryError, FbaError, ValueError, OSError) as e:
            self.error(str(e))
            return False
        self.project = project
        self.poses = poses
        self._fill_pose_menu()
        self.undo_stack.clear()
        self.set_scene(scene)
        self.pose.restore(project.pose)
        self.undo_stack.setClean()
        self.add_recent(str(path))
        self._update_title()
        return True

    def open_face_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open face", "", "Face (*.npz);;All files (*)")
        if path:
            self.open_face(path)

    def open_face(self, path: "str | os.PathLike[str]") -> bool:
        try:
            scene = load_scene(path, None, None)
        except (FbaError, ValueError, OSError) as e:
            self.error(str(e))
            return False
        scene.library = self.scene.library
        self.project.face = str(path)
        self.set_scene(scene)
        return True

    def load_rig_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Load rig", "", "Rig (*.json)")
        if path:
            self.load_rig(path)

    def load_rig(self, path: "str | os.PathLike[str]") -> bool:
        """Use a rig file for the current face (it must have been made for a mesh of the same size)."""
        from muscles.rig_file import load_rig

        try:
            rig = load_rig(path)
            check_rig_fits(self.face, rig, str(path))
        except (FbaError, ValueError) as e:
            self.error(str(e))
            return False
        scene = Scene(self.face, rig, library=self.scene.library)
        scene.rebuild_deformer()
        self.project.rig = str(path)
        self.undo_stack.clear()
        self.set_scene(scene)
        return True

    def save_rig_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save rig", self.project.rig or "", "Rig (*.json)")
        if path:
            self.save_rig(path)

    def save_rig(self, path: "str | os.PathLike[str]") -> bool:
        """Write the (tuned) rig; the project then refers to it."""
        from muscles.rig_file import save_rig

        try:
            save_rig(self.rig, path)
        except (FbaError, OSError) as e:
            self.error(f"cannot save rig {path}: {e}")
            return False
        self.project.rig = str(path)
        self.rig_modified = False
        self.statusBar().showMessage(f"saved rig {path}", 5000)
        return True

    # -- the user's pose library ---------------------------------------------------------------
    def save_pose_dialog(self) -> None:
        name, ok = QInputDialog.getText(self, "Save pose", "Name of the expression:")
        if not ok or not name.strip():
            return
        path = self.poses.path
        if path is None:
            path, _ = QFileDialog.getSaveFileName(self, "Pose library", "poses.json", "Pose library (*.json)")
            if not path:
                return
        self.save_pose(name, path)

    def save_pose(self, name: str, path: "str | os.PathLike[str] | None" = None) -> bool:
        """Store the current pose under `name` in the user library and write the library file."""
        try:
            self.poses.add(name, self.pose.state())
            saved = self.poses.save(path)
        except (PoseLibraryError, OSError) as e:
            self.error(f"cannot save pose {name!r}: {e}")
            return False
        self.project.library = str(saved)
        self._fill_pose_menu()
        self.statusBar().showMessage(f"saved pose {name!r} to {saved}", 5000)
        return True

    def load_pose(self, name: str) -> None:
        """Apply a named pose from the user library (one undo step)."""
        self.push_pose(self.poses.get(name), f"load pose {name}", "library")

    def open_pose_library_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open pose library", "", "Pose library (*.json)")
        if path:
            self.open_pose_library(path)

    def open_pose_library(self, path: "str | os.PathLike[str]") -> bool:
        try:
            self.poses = load_pose_library(path)
        except PoseLibraryError as e:
            self.error(str(e))
            return False
        self.project.library = str(path)
        self._fill_pose_menu()
        return True

    def _fill_pose_menu(self) -> None:
        self.pose_menu.clear()
        for n in self.poses.names():
            self.pose_menu.addAction(n).triggered.connect(lambda _=False, n=n: self.load_pose(n))
        self.pose_menu.setEnabled(bool(self.poses.names()))

    def import_face_dialog(self) -> None:
        mesh, _ = QFileDialog.getOpenFileName(self, "Import a head mesh", "",
                                              "Meshes (*.obj *.ply *.stl *.vtk *.vtp *.wfm);;All files (*)")
        if not mesh:
            return
        fps, _ = QFileDialog.getOpenFileName(self, "Its feature points", str(Path(mesh).parent),
                                             "Feature points (*.json *.txt *.fp);;All files (*)")
        if fps:
            self.import_face(mesh, fps)

    def import_face(self, mesh: "str | os.PathLike[str]", feature_points: "str | os.PathLike[str]") -> bool:
        """Import a user's head (muscles.faces.importer), rig it from the default rig, and show it. The face is
        written beside the mesh as `<mesh>.face.npz`, so the project can refer to it."""
        from muscles.faces.featurefile import read_feature_points
        from muscles.faces.importer import import_face
        from muscles.faces.mesh import save_face

        try:
            face, report = import_face(mesh, read_feature_points(feature_points))
            target = Path(mesh).with_suffix(".face.npz")
            save_face(face, target)
            self.set_face(face)
        except (FbaError, ValueError, OSError) as e:
            self.error(str(e))
            return False
        self.project.face = str(target)
        self.statusBar().showMessage(f"imported {mesh} ({face.n_vertices} vertices), saved as {target}", 10000)
        return True

    def maybe_discard(self) -> bool:
        """True if there are no unsaved edits, or the user chose to save or discard them."""
        if not self.is_modified() or not self.prompt_unsaved:
            return True
        seq = getattr(self, "sequence", None)
        note = seq.unsaved_note() if seq is not None else ""
        answer = QMessageBox.question(
            self, APP_NAME, f"{self.project.title} has unsaved changes. Save the project?{note}",
            QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard | QMessageBox.StandardButton.Cancel,
        )
        if answer == QMessageBox.StandardButton.Save:
            return self.save_project()
        return answer == QMessageBox.StandardButton.Discard

    # -- settings ------------------------------------------------------------------------------
    def recent_files(self) -> list[str]:
        v = self.settings.value("recent_files", [])
        if isinstance(v, str):
            v = [v]
        return [str(x) for x in (v or [])]

    def add_recent(self, path: str) -> None:
        path = str(Path(path).resolve())
        files = [path] + [p for p in self.recent_files() if p != path]
        self.settings.setValue("recent_files", files[:MAX_RECENT])
        self._fill_recent_menu()

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        for p in self.recent_files():
            act = self.recent_menu.addAction(os.path.basename(p))
            act.setToolTip(p)
            act.triggered.connect(lambda _=False, p=p: self.maybe_discard() and self.open_file(p))
        self.recent_menu.setEnabled(bool(self.recent_files()))
