"""The main window's feature points: which one is under the pointer, selecting one (and the muscle that
moves it), and the hover read-out with the ids of the hovered group.

Why a mixin: like `window_muscles`, the window's seams (`select_feature_point`, `feature_point_at` ...)
stay methods of the window while this part of it reads on its own (and the window stays under 500 lines).
"""

from __future__ import annotations

import numpy as np

from codec.faps import FAPS
from codec.fdp import feature_point
from editor.panels.fap_filter import faps_of_feature_point


def fp_group(fp_id: str | None) -> str | None:
    """A feature point's group ("2" for 2.1)."""
    return fp_id.split(".", 1)[0] if fp_id else None


class PointActions:
    """Feature-point picking of `MainWindow` (a mixin: it uses the window's face, rig, panels and overlays)."""

    # -- picking and status --------------------------------------------------------------------
    def feature_point_at(self, vertex: int) -> str | None:
        """The feature point nearest the vertex, if it is within 3 % of the face's size."""
        fps = self.face.fp_positions()
        if not fps:
            return None
        ids = list(fps)
        pos = np.array([fps[i] for i in ids])
        p = self.face.points[vertex]
        d = np.linalg.norm(pos - p, axis=1)
        size = float(np.ptp(self.face.points, axis=0).max())
        j = int(np.argmin(d))
        return ids[j] if d[j] <= 0.03 * size else None

    def select_feature_point(self, fp_id: str | None) -> None:
        """Select a feature point: the FAP panel shows the FAPs that move it, the muscle panel the muscle
        that moves it, and the view writes the ids of its group."""
        self.selected_fp = fp_id
        self.fap_panel.set_filter(fp_id or "")
        vertex = self.face.feature_points.get(fp_id, -1) if fp_id else -1
        self.overlays.mark(vertex, self.viewport.points)
        self.overlays.set_label_group(fp_group(fp_id))
        muscle = self.muscle_of_feature_point(fp_id) if fp_id else None
        if muscle is not None and muscle != self.selected_muscle:
            self.select_muscle(muscle)  # renders
        else:
            self.viewport.render()
        if fp_id:
            names = ", ".join(FAPS[n - 1].name for n in faps_of_feature_point(fp_id)) or "no FAP"
            more = f"; muscle {muscle}" if muscle else ""
            self.statusBar().showMessage(f"feature point {fp_id}: {names}{more}", 8000)

    def muscle_of_feature_point(self, fp_id: str) -> str | None:
        """The muscle that moves a feature point: the parallel muscle whose control point it is, else the
        first muscle driven by a FAP of that point."""
        rig = self.rig
        if rig is None:
            return None
        for m in rig.muscles:
            if getattr(m, "point", None) == fp_id:
                return m.name
            if any(c.point == fp_id for c in getattr(m, "controls", [])):
                return m.name
        for n in faps_of_feature_point(fp_id):
            found = rig.muscles_for_fap(n)
            if found:
                return found[0].name
        return None

    def _on_vertex_clicked(self, vertex: int) -> None:
        fp = self.feature_point_at(vertex)
        if fp is not None:
            self.select_feature_point(fp)

    def _on_vertex_hovered(self, vertex: int) -> None:
        fp = self.feature_point_at(vertex) if vertex >= 0 else None
        group = fp_group(fp) or fp_group(self.selected_fp)
        if group != self.overlays.label_group:
            self.overlays.set_label_group(group)
            if self.overlays.visible["feature_points"]:
                self.viewport.render()
        if vertex < 0:
            self.hover_label.setText("")
            return
        p = self.viewport.points[vertex]
        text = f"vertex {vertex}  ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) mm"
        if fp is not None:
            try:
                desc = feature_point(fp).description
            except KeyError:
                desc = ""
            text += f"   feature point {fp} {desc}"
        self.hover_label.setText(text)

