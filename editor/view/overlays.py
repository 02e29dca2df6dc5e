"""Viewport overlays: feature points with their ids, parallel muscles' R regions (spheres; a brow's, capsules),
orbicular muscles' control and outer-R ellipses, and (in the viewport itself) the weight heat map.

Actors are built once per scene (`rebuild`) and per muscle edit (`update_muscle`); per frame only
the feature-point positions are written in place (`follow`). To leave the face readable, feature-point
ids are written only for one group (the hovered or the selected point's, `label_group`), and only the
selected parallel muscle's R sphere is drawn unless `all_regions` is set. The geometry of each overlay comes
from `muscle_geometry.py` (no Qt, tested headless), so what is drawn and what is tested agree.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from vtkmodules.vtkCommonCore import vtkStringArray
from vtkmodules.vtkRenderingCore import vtkActor2D
from vtkmodules.vtkRenderingLabel import vtkLabeledDataMapper

from editor.view.muscle_geometry import MuscleShape, muscle_shapes

KINDS = ("feature_points", "regions", "ellipses")
#: vertex groups inside the head (teeth, tongue, mouth interior): their feature points get no label
INSIDE_GROUPS = ("tongue", "teeth_upper", "teeth_lower", "mouth_interior")
FP_COLOR = (1.0, 0.85, 0.1)
REGION_COLOR = (0.2, 0.6, 1.0)
SELECTED_COLOR = (1.0, 0.3, 0.3)
ELLIPSE_COLOR = (0.1, 1.0, 0.5)
OUTER_COLOR = (0.9, 0.4, 1.0)


class Overlays:
    def __init__(self, viewport) -> None:
        self.viewport = viewport
        self.visible = {k: False for k in KINDS}
        self.fp_ids: list[str] = []
        self.fp_vertices = np.zeros(0, np.int64)
        self.fp_static = np.zeros((0, 3))
        self.fp_mesh: pv.PolyData | None = None
        self._fp_actors: list = []
        self.shapes: dict[str, MuscleShape] = {}
        self.spheres: dict[str, pv.PolyData] = {}
        self.curves: dict[str, dict[str, pv.PolyData]] = {}
        self._muscle_actors: dict[str, list] = {}
        self.selected: str | None = None
        self.all_regions = False  # draw every parallel muscle's R sphere, not only the selected one's
        self.label_group: str | None = None  # the feature-point group whose ids are written ("2" for 2.x)
        self._labels: list[str] = []  # every feature point's label ("" for points inside the head)
        self._label_array: vtkStringArray | None = None
        self._face = None
        self._rig = None
        self.built = False
        self.marked_vertex = -1  # the selected feature point's vertex, drawn as a red marker
        self._mark_mesh: pv.PolyData | None = None
        self._mark_actor = None

    def mark(self, vertex: int, points: np.ndarray) -> None:
        """Show a red marker on one vertex (the selected feature point); -1 hides it."""
        self.marked_vertex = int(vertex)
        if self._mark_actor is None:
            self._mark_mesh = pv.PolyData(np.zeros((1, 3)))
            self._mark_actor = self.viewport.plotter.add_mesh(
                self._mark_mesh, color=SELECTED_COLOR, point_size=16, render_points_as_spheres=True, lighting=False,
                pickable=False, reset_camera=False, render=False)
        self._mark_actor.SetVisibility(vertex >= 0)
        if vertex >= 0:
            self._mark_mesh.points[0] = points[vertex]
            self._mark_mesh.GetPoints().Modified()

    # -- building ------------------------------------------------------------------------------
    def rebuild(self, face, rig) -> None:
        """Forget the old face's overlays; the new ones are built when an overlay is first shown (all kinds
        at once, so later toggling is cheap) — a window that never shows them never pays for them."""
        plotter = self.viewport.plotter
        for a in self._fp_actors + [x for v in self._muscle_actors.values() for x in v]:
            plotter.remove_actor(a, render=False)
        self._fp_actors, self._muscle_actors = [], {}
        self.shapes, self.spheres, self.curves = {}, {}, {}
        self.fp_mesh = None
        self._face, self._rig = face, rig
        self.built = False
        if self._mark_actor is not None:
            self._mark_actor.SetVisibility(False)
        self.marked_vertex = -1
        if any(self.visible.values()):
            self._build()

    def _build(self) -> None:
        plotter = self.viewport.plotter
        face, rig = self._face, self._rig
        self.built = True
        fps = face.fp_positions()
        self.fp_ids = list(fps)
        self.fp_vertices = np.array([face.feature_points.get(i, -1) for i in self.fp_ids], np.int64)
        self.fp_static = np.array([fps[i] for i in self.fp_ids], float).reshape(-1, 3)
        self.fp_mesh = pv.PolyData(self.fp_static.copy())
        ids = vtkStringArray()
        ids.SetName("ids")
        inside = set()
        for g in INSIDE_GROUPS:
            inside |= set(np.asarray(face.groups.get(g, [])).tolist())
        # labels are 2-D and not depth tested: points inside the head get none (their markers are)
        self._labels = ["" if v < 0 or int(v) in inside else i for i, v in zip(self.fp_ids, self.fp_vertices,
                                                                                strict=True)]
        for _ in self._labels:
            ids.InsertNextValue("")
        self._label_array = ids
        self.fp_mesh.GetPointData().AddArray(ids)
        self._write_labels()
        pts_actor = plotter.add_mesh(self.fp_mesh, color=FP_COLOR, point_size=9, render_points_as_spheres=True,
                                     lighting=False, pickable=False, reset_camera=False, render=False)
        labels = vtkLabeledDataMapper()
        labels.SetInputData(self.fp_mesh)
        labels.SetLabelModeToLabelFieldData()
        labels.SetFieldDataName("ids")
        tp = labels.GetLabelTextProperty()
        tp.SetFontSize(11)
        tp.SetColor(1.0, 1.0, 0.6)
        tp.SetShadow(True)
        tp.SetBold(False)
        label_actor = vtkActor2D()
        label_actor.SetMapper(labels)
        plotter.add_actor(label_actor, reset_camera=False, render=False)
        self._fp_actors = [pts_actor, label_actor]
        self.shapes = muscle_shapes(face, rig) if rig is not None else {}
        self.spheres, self.curves = {}, {}
        for name in self.shapes:
            self._build_muscle(name)
        self._apply_visibility()

    def set_label_group(self, group: str | None) -> None:
        """Write the ids of one feature-point group only (None: no ids)."""
        if group != self.label_group:
            self.label_group = group
            self._write_labels()

    def shown_labels(self) -> list[str]:
        if self._label_array is None:
            return []
        return [t for t in (self._label_array.GetValue(i) for i in range(self._label_array.GetNumberOfValues())) if t]

    def _write_labels(self) -> None:
        if self._label_array is None:
            return
        prefix = f"{self.label_group}." if self.label_group else None
        for i, text in enumerate(self._labels):
            self._label_array.SetValue(i, text if prefix and text.startswith(prefix) else "")
        self._label_array.Modified()
        self.fp_mesh.GetPointData().Modified()

    def set_all_regions(self, on: bool) -> None:
        self.all_regions = bool(on)
        self._apply_visibility()

    def _build_muscle(self, name: str) -> None:
        plotter = self.viewport.plotter
        for a in self._muscle_actors.pop(name, []):
            plotter.remove_actor(a, render=False)
        shape = self.shapes[name]
        colour = SELECTED_COLOR if name == self.selected else None
        actors = []
        if shape.kind == "parallel":
            sphere = pv.Sphere(radius=shape.radius, center=shape.centre, theta_resolution=24, phi_resolution=16)
            if shape.line is not None:
                sphere = _capsule(shape, sphere)
            self.spheres[name] = sphere
            actors.append(plotter.add_mesh(sphere, color=colour or REGION_COLOR, opacity=0.13, lighting=False,
                                           pickable=False, reset_camera=False, render=False))
        else:
            self.curves[name] = {}
            for which, pts, col in (("control", shape.control_curve, ELLIPSE_COLOR),
                                    ("outer", shape.outer_curve, OUTER_COLOR)):
                line = pv.lines_from_points(pts)
                self.curves[name][which] = line
                actors.append(plotter.add_mesh(line, color=colour or col, line_width=3 if colour else 2,
                                               lighting=False, pickable=False, reset_camera=False, render=False))
            for k, pts in enumerate(shape.reach_curves):  # a corner's reach: thin, the ring's outer colour
                line = pv.lines_from_points(pts)
                self.curves[name][f"reach{k}"] = line
                actors.append(plotter.add_mesh(line, color=colour or OUTER_COLOR, line_width=2 if colour else 1,
                                               opacity=0.7, lighting=False, pickable=False, reset_camera=False,
                                               render=False))  # fmt: skip
        self._muscle_actors[name] = actors

    def update_muscle(self, name: str) -> None:
        """Redraw one muscle's overlay after its parameters changed."""
        if not self.built:
            return
        self.shapes[name] = muscle_shapes(self._face, self._rig, [name])[name]
        self._build_muscle(name)
        self._apply_visibility()

    def select(self, name: str | None) -> None:
        old, self.selected = self.selected, name
        if not self.built:
            return
        for n in {old, name} - {None}:
            if n in self.shapes:
                self._build_muscle(n)
        self._apply_visibility()

    # -- per frame -----------------------------------------------------------------------------
    def follow(self, points: np.ndarray) -> None:
        """Move the feature-point markers to the deformed vertices (virtual points stay put)."""
        if self.marked_vertex >= 0:
            self._mark_mesh.points[0] = points[self.marked_vertex]
            self._mark_mesh.GetPoints().Modified()
        if self.fp_mesh is None or not self.visible["feature_points"]:
            return
        on_mesh = self.fp_vertices >= 0
        pos = self.fp_static.copy()
        pos[on_mesh] = points[self.fp_vertices[on_mesh]]
        self.fp_mesh.points[:] = pos
        self.fp_mesh.GetPoints().Modified()

    def set_visible(self, kind: str, on: bool) -> None:
        if kind not in self.visible:
            raise KeyError(f"no overlay {kind!r} (one of {', '.join(KINDS)})")
        self.visible[kind] = bool(on)
        if on and not self.built and self._face is not None:
            self._build()
        if kind == "feature_points" and on:
            self.follow(self.viewport.points)
        self._apply_visibility()

    def _apply_visibility(self) -> None:
        for a in self._fp_actors:
            a.SetVisibility(self.visible["feature_points"])
        for name, actors in self._muscle_actors.items():
            on = self._muscle_shown(name)
            for a in actors:
                a.SetVisibility(on)

    def _muscle_shown(self, name: str) -> bool:
        if self.shapes[name].kind == "parallel":
            return self.visible["regions"] and (self.all_regions or name == self.selected)
        return self.visible["ellipses"]

    def actors_visible(self, kind: str) -> bool:
        if kind == "feature_points":
            return all(a.GetVisibility() for a in self._fp_actors)
        names = [n for n, s in self.shapes.items() if (s.kind == "parallel") == (kind == "regions")]
        names = [n for n in names if self._muscle_shown(n)]
        return bool(names) and all(a.GetVisibility() for n in names for a in self._muscle_actors[n])

    def shown_muscles(self) -> list[str]:
        """The muscles whose overlay is drawn now."""
        return [n for n, actors in self._muscle_actors.items() if actors and actors[0].GetVisibility()]


def _capsule(shape: MuscleShape, sphere: pv.PolyData) -> pv.PolyData:
    """A family muscle's region: a tube of radius R round its stretch of the line, flat where a neighbour's share
    takes over (at the neighbour's point), round (half of ``sphere``) where the stretch ends at its own point."""
    line, r = shape.line, shape.radius
    own_first = bool(np.allclose(line[0], shape.centre))
    own_end = own_first or bool(np.allclose(line[-1], shape.centre))
    parts = [pv.lines_from_points(line).tube(radius=r, n_sides=24, capping=not own_end).triangulate()]
    if own_end:
        inward = (line[1] - line[0]) if own_first else (line[-2] - line[-1])
        far, back = (line[-1], line[-1] - line[-2]) if own_first else (line[0], line[0] - line[1])
        parts.append(sphere.clip(normal=inward, origin=shape.centre).triangulate())
        parts.append(pv.Disc(center=far, inner=0.0, outer=r, normal=back, c_res=24).triangulate())
    out = parts[0]
    for p in parts[1:]:
        out = out.merge(p)
    return out
