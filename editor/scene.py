"""The scene the window shows: a face, its rig, the deformer and the expression/viseme library.

This is the editor's one adapter onto `muscles/` (no Qt here): the window asks the scene for the
resolved FAP vector of a pose and for the deformed points, and never calls `muscles` itself. If a
part of the muscles API is not importable, the scene says so in `missing` and degrades visibly
(neutral face, high-level FAPs ignored) rather than pretending.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from codec.faps import N_FAPS
from codec.fapu import Fapu
from editor.pose import PoseState


@dataclass
class Scene:
    face: object  # muscles.face.FaceMesh
    rig: object | None = None  # muscles.rig.Rig
    deformer: object | None = None  # muscles.deform.Deformer
    library: object | None = None  # muscles.resolve.Library
    missing: list[str] = field(default_factory=list)

    @property
    def fapu(self) -> Fapu | None:
        fapu = getattr(self.rig, "fapu", None)
        if isinstance(fapu, Fapu):
            return fapu
        try:
            return Fapu.from_feature_points(self.face.fp_positions())
        except (ValueError, KeyError):
            return None

    def resolve(self, state: PoseState) -> np.ndarray:
        """The low-level FAP vector the face shows for this pose (viseme and expression folded in)."""
        low = np.asarray(state.values, dtype=np.int64)
        if self.library is None:
            return low.copy()
        from muscles.resolve import resolve_pose

        vis = state.viseme
        expr = state.expression
        out = resolve_pose(low, viseme=(vis[0], vis[1], vis[2]), expression=(expr[0], expr[1], expr[2], expr[3]),
                           library=self.library, init_face=bool(expr[4]))
        return np.asarray(out).astype(np.int64).reshape(N_FAPS)

    def contributions(self, state: PoseState) -> np.ndarray:
        """What the viseme and expression add to each low-level FAP (resolved minus the sliders)."""
        return self.resolve(state) - np.asarray(state.values, dtype=np.int64)

    def deform(self, resolved68: np.ndarray) -> np.ndarray:
        if self.deformer is None:
            return np.asarray(self.face.points, dtype=np.float64).copy()
        return np.asarray(self.deformer.deform(resolved68), dtype=np.float64)

    def rebuild_deformer(self) -> None:
        if self.rig is None:
            self.deformer = None
            return
        from muscles.deform import Deformer

        self.deformer = Deformer(self.face, self.rig)


def load_scene(face_path: "str | os.PathLike[str] | None" = None, rig_path: "str | os.PathLike[str] | None" = None,
               library_path: "str | os.PathLike[str] | None" = None) -> Scene:
    """The default face (or the one at face_path), the default rig for it (or rig_path), its deformer and library."""
    from muscles.face import load_face

    face = load_face(face_path)
    scene = Scene(face)
    try:
        from muscles import rig as rig_mod

        scene.rig = rig_mod.load_rig(rig_path) if rig_path else _default_rig(rig_mod, face)
    except ImportError as e:
        scene.missing.append(f"muscles.rig ({e})")
    if scene.rig is not None:
        try:
            scene.rebuild_deformer()
        except ImportError as e:
            scene.missing.append(f"muscles.deform ({e})")
    try:
        from muscles import resolve as resolve_mod

        scene.library = resolve_mod.load_library(library_path) if library_path else resolve_mod.default_library()
    except ImportError as e:
        scene.missing.append(f"muscles.resolve ({e})")
    return scene


def _default_rig(rig_mod, face):
    try:
        return rig_mod.default_rig(face)
    except TypeError:
        return rig_mod.default_rig()
