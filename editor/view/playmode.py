"""What the window draws while a sequence plays: only what moves.

Why: on software GL under load every widget repaint and every overlay actor is paid per frame, and the
frames that cost too much are dropped (25 fps streams played at 3-7 fps). While playing, the face mesh
is the one thing updated per frame: the overlays (feature points, R spheres, ellipses, the selected
point's marker) are hidden, the FAP and high-level panels are not rewritten, and the view can draw a
decimated preview of the face (View > "Decimated preview while playing"). Stopping puts everything back
and refreshes the panels once, so a paused frame is shown exactly.
"""

from __future__ import annotations

import numpy as np

from editor.view.overlays import KINDS

#: the preview keeps this share of the triangles (the lips, lids and eyes keep their own edges: decimation
#: removes vertices but never joins separate surfaces)
PREVIEW_KEEP = 0.35


def preview_mesh(points: np.ndarray, triangles: np.ndarray, keep: float = PREVIEW_KEEP):
    """A decimated copy of the mesh whose vertices are a subset of the original's: (vertex indices into the
    original, triangles over those indices). vtkDecimatePro removes vertices and re-triangulates the holes
    without moving the vertices it keeps, so the preview follows the deformed face by indexing."""
    import pyvista as pv  # noqa: PLC0415
    from scipy.spatial import cKDTree  # noqa: PLC0415
    from vtkmodules.vtkFiltersCore import vtkDecimatePro  # noqa: PLC0415

    tri = np.asarray(triangles, dtype=np.int64)
    mesh = pv.PolyData(np.asarray(points, dtype=np.float64),
                       np.hstack([np.full((len(tri), 1), 3, np.int64), tri]).ravel())
    dec = vtkDecimatePro()
    dec.SetInputData(mesh)
    dec.SetTargetReduction(1.0 - keep)
    dec.PreserveTopologyOn()  # no holes, no joined surfaces
    dec.SplittingOff()
    dec.BoundaryVertexDeletionOff()  # the lips', lids' and eyes' rims stay where they are
    dec.SetFeatureAngle(30.0)
    dec.Update()
    out = pv.wrap(dec.GetOutput())
    dist, idx = cKDTree(mesh.points).query(np.asarray(out.points))
    if len(idx) == 0 or float(np.max(dist)) > 1e-9:
        raise ValueError("decimation moved vertices: no preview")
    faces = np.asarray(out.faces).reshape(-1, 4)[:, 1:]
    return idx.astype(np.int64), faces.astype(np.int64)


class PlayMode:
    """Enter when playback starts, leave when it stops (the window's `set_playing`)."""

    def __init__(self, window) -> None:
        self.window = window
        self.active = False
        self.use_preview = False
        self._saved: dict[str, bool] = {}
        self._marked = -1

    def enter(self) -> None:
        if self.active:
            return
        w = self.window
        self.active = True
        ov = w.overlays
        self._saved = dict(ov.visible)
        for kind in KINDS:
            if ov.visible[kind]:
                ov.set_visible(kind, False)
        self._marked = ov.marked_vertex
        if self._marked >= 0:
            ov.mark(-1, w.viewport.points)
        if self.use_preview:
            w.viewport.use_preview(True)

    def leave(self) -> None:
        if not self.active:
            return
        w = self.window
        self.active = False
        w.viewport.use_preview(False)
        ov = w.overlays
        for kind, on in self._saved.items():
            if on:
                ov.set_visible(kind, True)
        if self._marked >= 0:
            ov.mark(self._marked, w.viewport.points)
        w.refresh()  # the panels and overlays of the frame shown
