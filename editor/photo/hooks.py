"""Photo faces in the main window: File menu actions, the `.json` opener, and the textured display.

`install(window)` adds *Open photo face…* and *Place points on a photo…* to the File menu and lets
`window.open_file` open photo-face files. `show_photo_face(window, face)` swaps the window's face for the
photo (`window.set_face`), puts the photo's deformer in the scene (it keeps the lips from crossing and the
picture from folding), and textures the viewport's mesh with the picture; sliders, overlays, heat map,
timeline, playback and export then work on it as on any face, because it is a FaceMesh with a rig.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from PySide6.QtGui import QAction
from PySide6.QtWidgets import QFileDialog

from codec.errors import FbaError
from muscles.photo.face import FORMAT, PhotoFace
from muscles.photo.scene import photo_scene

PHOTO_SUFFIX = ".json"


def install(window) -> None:
    """Add the photo-face actions to the window's File menu (before Quit) and register the file opener."""
    menu = window.menus["File"]
    before = getattr(window, "actions", {}).get("quit")
    acts = []
    for key, text, slot in (
        ("open_photo_face", "Open p&hoto face…", lambda: open_photo_face_dialog(window)),
        ("place_photo", "Place points on a photo…", lambda: place_points_dialog(window)),
        ("save_photo_face", "Save photo face as…", lambda: save_photo_face_dialog(window)),
    ):
        act = QAction(text, window)
        act.triggered.connect(slot)
        if before is not None:
            menu.insertAction(before, act)
        else:
            menu.addAction(act)
        if hasattr(window, "actions"):
            window.actions[key] = act
        acts.append(act)
    if before is not None:
        menu.insertSeparator(before)
    previous = window.file_openers.get(PHOTO_SUFFIX)

    def open_json(path: "str | os.PathLike[str]") -> bool:
        if _is_photo_face(path) or previous is None:
            return open_photo_face(window, path)
        return bool(previous(path))

    window.file_openers[PHOTO_SUFFIX] = open_json
    window.photo_actions = acts
    _remember_in_projects(window)


EXTRAS_KEY = "photo_face"


def _remember_in_projects(window) -> None:
    """A project saved while a photo face is shown names it (``extras.photo_face``); opening it shows it again.

    The project's own ``face`` field names a 3-D face file (.npz) and stays as it is; opening another face
    forgets the photo.
    """
    original_open = window.open_project

    def open_project(path) -> bool:
        ok = original_open(path)
        ref = window.project.extras.get(EXTRAS_KEY) if ok else None
        if ref:
            p = Path(ref)
            if not p.is_absolute() and window.project.path is not None:
                p = Path(window.project.path).parent / p
            return open_photo_face(window, p)
        return ok

    window.open_project = open_project  # the dialog and the recent menu look it up on the instance
    from editor.project import SUFFIX  # noqa: PLC0415

    if SUFFIX in window.file_openers:
        window.file_openers[SUFFIX] = open_project
    original_face = window.open_face

    def open_face(path) -> bool:
        ok = original_face(path)
        if ok:
            window.project.extras.pop(EXTRAS_KEY, None)
        return ok

    window.open_face = open_face


def _is_photo_face(path: "str | os.PathLike[str]") -> bool:
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and data.get("format") == FORMAT


def open_photo_face(window, path: "str | os.PathLike[str]") -> bool:
    """Show the photo face stored at path; errors go to the window's error box and return False."""
    try:
        show_photo_face(window, path)
    except FbaError as e:
        window.error(str(e))
        return False
    if hasattr(window, "add_recent"):
        window.add_recent(str(path))
    return True


def open_photo_face_dialog(window) -> None:
    path, _ = QFileDialog.getOpenFileName(window, "Open a photo face", "", "Photo faces (*.json)")
    if path:
        open_photo_face(window, path)


def place_points_dialog(window):
    """Open the placement dialog (window-modal, not blocking); *Use in editor* shows the result. Returns it."""
    from editor.photo.placement import PhotoPlacementDialog  # noqa: PLC0415

    dlg = PhotoPlacementDialog(window)

    def use() -> None:
        try:
            show_photo_face(window, dlg.photo_face())
        except FbaError as e:
            window.error(str(e))

    dlg.accepted.connect(use)
    dlg.open()
    window.photo_placement = dlg
    return dlg


def save_photo_face(window, path: "str | os.PathLike[str]") -> bool:
    """Save the shown photo face with the muscle radii tuned in the editor as its ``rig`` tweaks."""
    from muscles.photo.scene import rig_tweaks  # noqa: PLC0415

    ps = getattr(window, "photo_scene", None)
    if ps is None or window.scene.face is not ps.face:
        window.error("no photo face is shown: open or place one first")
        return False
    try:
        ps.photo.rig = rig_tweaks(ps.face, window.scene.rig)
        ps.photo.save(path)
    except (FbaError, OSError) as e:
        window.error(f"{path}: {e}")
        return False
    window.project.extras[EXTRAS_KEY] = str(Path(path).resolve())
    return True


def save_photo_face_dialog(window) -> None:
    path, _ = QFileDialog.getSaveFileName(window, "Save the photo face", "", "Photo faces (*.json)")
    if path:
        save_photo_face(window, path if path.endswith(".json") else path + ".json")


def show_photo_face(window, face: "PhotoFace | str | os.PathLike[str]"):
    """Make the photo face the window's face; returns the PhotoScene."""
    ps = photo_scene(face if isinstance(face, PhotoFace) else Path(face))
    window.set_face(ps.face, ps.rig)
    window.scene.deformer = ps.deformer  # the photo's rules on top of the project's deformer
    texture_viewport(window.viewport, ps.face)
    window.photo_scene = ps
    if hasattr(window, "project"):
        if ps.photo.source is not None:
            window.project.extras[EXTRAS_KEY] = str(Path(ps.photo.source).resolve())
        else:  # placed but not saved: a project cannot name it
            window.project.extras.pop(EXTRAS_KEY, None)
    window.refresh()
    if hasattr(window, "fapu_label"):
        fapu = ps.rig.fapu
        units = "  ".join(f"{k} {getattr(fapu, k):.4f}" for k in ("ES", "ENS", "MNS", "MW", "IRISD"))
        window.fapu_label.setText(f"FAPU (pixels per unit): {units}  AU 1e-5 rad")
    return ps


def texture_viewport(viewport, face_mesh) -> None:
    """Texture the viewport's current mesh with the photo and show it unlit (a picture has its own light)."""
    tex = face_mesh.texture
    mesh = viewport.mesh
    mesh.active_texture_coordinates = tex.tcoords
    # a new array: the viewport's one may share memory with face.colors, which other renderers still use
    mesh.point_data["rgb"] = tex.colors.copy()
    import pyvista as pv  # noqa: PLC0415

    texture = pv.Texture(tex.image)
    texture.interpolate = True
    viewport.actor.SetTexture(texture)
    prop = viewport.actor.GetProperty()
    prop.SetLighting(False)
    viewport.photo_texture = texture
