"""The 3-D viewport: one pyvistaqt QtInteractor showing the face mesh, updated in place.

Per frame the editor only writes new points into the existing mesh and renders once
(`set_points`); actors are built once per face (`set_face`), so a photo face or another head can
replace the default one without rebuilding the window.

Lighting is baked per vertex (`editor.view.shading`): the face is drawn unlit, with colours lit on the
CPU from the one headlight, recomputed at the start of a render when the points or the camera changed.
Why: on software GL (llvmpipe) VTK's per-fragment lighting was the largest part of a frame. A textured
face (a photo) keeps VTK's lighting through a vtkPolyDataNormals filter wired to the mesh.

Faces wound consistently outwards are drawn with back faces culled (`editor.view.culling`: about half
the triangles, the larger part of a frame on software GL), their open cards (eyelashes) on both sides.

Interaction renders without multisampling (FACE.md: 8x MSAA costs ~5x the frame time on software
GL); `render_still` turns MSAA on for one frame when a screenshot wants it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyvista as pv
from PySide6.QtCore import QObject, QTimer, Signal
from vtkmodules.vtkCommonCore import vtkLookupTable
from vtkmodules.vtkFiltersCore import vtkPolyDataNormals
from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
from vtkmodules.vtkRenderingCore import vtkActor, vtkCellPicker, vtkLight, vtkPolyDataMapper, vtkTextActor

from editor.view.culling import draw_plan
from editor.view.native import make_interactor
from editor.view.shading import Material, VertexNormals, heat_colours, shade, viridis_table

SKIN_BACKGROUND = (0.16, 0.17, 0.2)
#: what the heat map says while it has nothing to show
HEAT_HINT = "select a muscle (Muscles tab, or click a feature point), or click a FAP's name, to see its weights"


def polydata(points: np.ndarray, triangles: np.ndarray) -> pv.PolyData:
    tri = np.asarray(triangles, dtype=np.int64)
    faces = np.hstack([np.full((len(tri), 1), 3, np.int64), tri]).ravel()
    return pv.PolyData(np.asarray(points, dtype=np.float64).copy(), faces)


@dataclass
class _Preview:
    mesh: pv.PolyData  # the decimated face
    indices: np.ndarray  # its vertices' indices in the face
    normals: VertexNormals
    cull: bool  # its triangles are wound consistently outwards


class _Picks(QObject):
    clicked = Signal(int)  # vertex id under a click (no drag)
    hovered = Signal(int)  # vertex id under the pointer, -1 for none


class Viewport:
    """Owns the plotter, the face mesh and its actor; overlays add their own actors beside it."""

    def __init__(self, parent=None) -> None:
        self.plotter = make_interactor(parent, multi_samples=0)
        self.plotter.set_background(SKIN_BACKGROUND)
        self._set_lights()
        self.widget = self.plotter
        self.picks = _Picks()
        self.mesh: pv.PolyData | None = None
        self.actor: vtkActor | None = None
        self._normals: vtkPolyDataNormals | None = None
        self._mapper: vtkPolyDataMapper | None = None
        self.heat_map = False
        self.textured = False
        self.material = Material()
        self._vertex_normals: VertexNormals | None = None
        self._normals_now: np.ndarray | None = None  # the normals of the points shown, None when stale
        self._shaded_for: tuple | None = None  # (camera position, focal point, colouring) last shaded
        self._heat_table = viridis_table()
        self._mode = "lit"
        self._preview: _Preview | None = None  # the decimated face drawn while playing, when asked for
        self.previewing = False
        self.legend: vtkScalarBarActor | None = None  # the heat map's colour bar
        self.has_weights = False  # the heat map has weights to show (else it says what to select)
        self.hint = vtkTextActor()
        self.hint.SetInput(HEAT_HINT)
        tp = self.hint.GetTextProperty()
        tp.SetFontSize(15)
        tp.SetColor(1.0, 1.0, 0.75)
        tp.SetShadow(True)
        self.hint.SetPosition(12, 12)
        self.hint.SetVisibility(False)
        self.plotter.add_actor(self.hint, reset_camera=False, render=False)
        self._focus: np.ndarray | None = None
        self.render_count = 0
        # a cell picker finds the front-most surface under the pointer (a point picker takes the point
        # nearest the ray, which may lie behind the face: inside the mouth, at the back of the head)
        self._picker = vtkCellPicker()
        self._picker.SetTolerance(0.0005)
        self._press_pos: tuple[int, int] | None = None
        self._hover_pos: tuple[int, int] | None = None
        self._hover_timer = QTimer()
        self._hover_timer.setSingleShot(True)
        self._hover_timer.setInterval(60)
        self._hover_timer.timeout.connect(self._pick_hover)
        #: an object with begin(x, y) -> bool, move(x, y), end(): Shift + left drag goes to it instead of the
        #: camera when begin accepts (the window uses it to drag a muscle's R in the view)
        self.drag_handler = None
        #: the same for a left drag without Shift that starts on a feature point (the window drags the point)
        self.point_handler = None
        self._handler_drag = None  # the handler of the drag under way
        style = self.plotter.iren.interactor.GetInteractorStyle()
        # an observer on the style replaces its default handler; these call the default unless a drag is ours
        style.AddObserver("LeftButtonPressEvent", self._style_press)
        style.AddObserver("MouseMoveEvent", self._style_move)
        style.AddObserver("LeftButtonReleaseEvent", self._style_release)
        self._style = style
        self.plotter.renderer.AddObserver("StartEvent", self._before_render)
        iren = self.plotter.iren
        iren.add_observer("LeftButtonPressEvent", self._on_press)
        iren.add_observer("LeftButtonReleaseEvent", self._on_release)
        iren.add_observer("MouseMoveEvent", self._on_move)

    def _set_lights(self) -> None:
        """One headlight instead of pyvista's five-light kit: on software GL every light is paid per pixel
        (measured here: about a fifth of the frame per extra light); ambient light fills the shadows."""
        ren = self.plotter.renderer
        ren.RemoveAllLights()
        head = vtkLight()
        head.SetLightTypeToHeadlight()
        head.SetIntensity(0.85)
        ren.AddLight(head)

    # -- the mesh ------------------------------------------------------------------------------
    def set_face(self, points: np.ndarray, triangles: np.ndarray, colors: np.ndarray,
                 focus: np.ndarray | None = None, texture: np.ndarray | None = None,
                 texture_coords: np.ndarray | None = None, chin: np.ndarray | None = None) -> None:
        """Replace the shown mesh (once per face, not per frame) and frame the camera on `focus` (points
        to keep in view, such as the feature points) or on the whole mesh. With `texture` ((H, W, 3) uint8)
        and `texture_coords` ((N, 2) in 0..1) the mesh is drawn textured (a photo face) instead of coloured.
        `chin` (feature point 2.1) lets a closed head be drawn with back faces culled (`draw_plan`)."""
        self._focus = None if focus is None or not len(focus) else np.asarray(focus, dtype=float)
        if self.actor is not None:
            self.plotter.remove_actor(self.actor, render=False)
        # a textured face keeps VTK's lighting, from normals of the triangles drawn: no doubled cards there
        self._chin = None if texture is not None else chin
        self._plan = draw_plan(triangles, points, self._chin)
        mesh = polydata(points, self._plan.triangles)
        # a copy: VTK would otherwise share the face's colour array, and a texture or heat map could write to it
        mesh.point_data["rgb"] = np.array(colors, dtype=np.uint8).reshape(-1, 3)
        mesh.point_data["weights"] = np.zeros(mesh.n_points)
        mesh.point_data["shade"] = mesh.point_data["rgb"].copy()  # the lit colours drawn (baked lighting)
        self._vertex_normals = VertexNormals(triangles, mesh.n_points)
        self._neutral, self._triangles = mesh.points.copy(), np.asarray(triangles)
        self._preview, self.previewing = None, False
        self._normals_now, self._shaded_for = None, None
        normals = vtkPolyDataNormals()
        normals.SetInputData(mesh)
        normals.SplittingOff()
        normals.ConsistencyOff()
        normals.AutoOrientNormalsOff()
        normals.ComputePointNormalsOn()
        normals.ComputeCellNormalsOff()
        mapper = vtkPolyDataMapper()
        lut = vtkLookupTable()  # the legend's (and a textured face's) colours: the same perceptual map
        lut.SetNumberOfTableValues(len(self._heat_table))
        for i, (r, g, b) in enumerate(self._heat_table):
            lut.SetTableValue(i, r / 255.0, g / 255.0, b / 255.0, 1.0)
        lut.SetTableRange(0.0, 1.0)
        mapper.SetLookupTable(lut)
        mapper.SetScalarRange(0.0, 1.0)
        if self.legend is None:
            self.legend = vtkScalarBarActor()
            self.legend.SetTitle("weight")
            self.legend.SetNumberOfLabels(3)
            self.legend.SetWidth(0.08)
            self.legend.SetHeight(0.4)
            self.legend.SetPosition(0.9, 0.05)
            self.legend.UnconstrainedFontSizeOn()  # the text keeps its size in a large view
            for tp in (self.legend.GetTitleTextProperty(), self.legend.GetLabelTextProperty()):
                tp.SetFontSize(12)
            self.plotter.add_actor(self.legend, reset_camera=False, render=False)
        self.legend.SetLookupTable(lut)
        actor = vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetInterpolationToPhong()
        prop.SetAmbient(self.material.ambient)
        prop.SetDiffuse(self.material.diffuse)
        prop.SetSpecular(self.material.specular)
        prop.SetSpecularPower(self.material.specular_power)
        self.mesh, self.actor, self._normals, self._mapper = mesh, actor, normals, mapper
        self._xyz = np.asarray(mesh.points)
        self.textured = texture is not None and texture_coords is not None
        if self.textured:
            mesh.active_texture_coordinates = np.asarray(texture_coords, dtype=np.float64).reshape(-1, 2)
            actor.SetTexture(pv.numpy_to_texture(np.ascontiguousarray(np.asarray(texture, dtype=np.uint8))))
            prop.SetAmbient(0.6)
            prop.SetDiffuse(0.4)
            prop.SetSpecular(0.0)
        self._apply_colouring()
        self.plotter.add_actor(actor, reset_camera=False, render=False)
        self._picker.InitializePickList()
        self._picker.AddPickList(actor)
        self._picker.PickFromListOn()
        self.front_view()

    def front_view(self) -> None:
        """Look at the face from the front (+z towards the viewer, +y up), framed on the mesh."""
        if self.mesh is None:
            return
        pts = self._focus if self._focus is not None else np.asarray(self.mesh.points)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        c = (lo + hi) / 2
        size = max(hi[0] - lo[0], hi[1] - lo[1]) * 1.15
        cam = self.plotter.camera
        cam.view_angle = 30.0
        distance = size / (2.0 * np.tan(np.radians(cam.view_angle / 2))) + hi[2] - c[2]
        cam.focal_point = tuple(c)
        cam.position = tuple(c + np.array([0.0, 0.0, distance]))
        cam.up = (0.0, 1.0, 0.0)
        self.plotter.renderer.ResetCameraClippingRange()

    def set_points(self, points: np.ndarray) -> None:
        """Write new vertex positions into the existing mesh and render once."""
        self._xyz[:] = points  # the mesh's own coordinates (pyvista's wrapper costs more than the copy)
        self.mesh.GetPoints().Modified()
        if self.previewing:
            self._preview.mesh.points[:] = self.mesh.points[self._preview.indices]
            self._preview.mesh.GetPoints().Modified()
        self._normals_now = None
        self.render()

    def use_preview(self, on: bool) -> bool:
        """Draw a decimated copy of the face (built once per face) instead of the face; False if there is none
        (a textured face keeps its mesh). Returns whether the preview is drawn."""
        on = bool(on) and self.mesh is not None and self._mode == "baked"
        if on and self._preview is None:
            from editor.view.playmode import preview_mesh  # noqa: PLC0415

            try:
                idx, tri = preview_mesh(self._neutral, self._triangles)
            except ValueError:
                return False
            plan = draw_plan(tri, self._neutral[idx], self._chin)
            mesh = polydata(self.mesh.points[idx], plan.triangles)
            mesh.point_data["shade"] = np.asarray(self.mesh.point_data["rgb"])[idx].copy()
            self._preview = _Preview(mesh, idx, VertexNormals(tri, len(idx)), plan.cull)
        if on == self.previewing:
            return on
        self.previewing = on
        if on:
            self._preview.mesh.points[:] = self.mesh.points[self._preview.indices]
            self._preview.mesh.GetPoints().Modified()
        self._mapper.SetInputData(self._preview.mesh if on else self.mesh)
        self.actor.GetProperty().SetBackfaceCulling(self._preview.cull if on else self._plan.cull)
        self._normals_now, self._shaded_for = None, None
        return on

    @property
    def points(self) -> np.ndarray:
        return np.asarray(self.mesh.points)

    def set_weights(self, weights: np.ndarray | None) -> None:
        """The heat map's scalars (0..1 per vertex); None clears them. Shown while `heat_map` is on."""
        self.has_weights = weights is not None
        w = np.zeros(self.mesh.n_points) if weights is None else np.asarray(weights, dtype=float)
        top = float(w.max()) if w.size and w.max() > 0 else 1.0
        self.mesh.point_data["weights"][:] = np.clip(w / top, 0.0, 1.0)
        self.mesh.GetPointData().GetArray("weights").Modified()
        self._shaded_for = None
        self._apply_colouring()

    def show_heat_map(self, on: bool) -> None:
        self.heat_map = bool(on)
        self._apply_colouring()

    @property
    def baked(self) -> bool:
        """Lighting baked per vertex (every face but a textured one, which VTK lights)."""
        return self.actor is not None and self.actor.GetTexture() is None and not self.textured

    def _apply_colouring(self) -> None:
        if self.legend is not None:
            self.legend.SetVisibility(self.heat_map and self.has_weights)
        self.hint.SetVisibility(self.heat_map and not self.has_weights)
        m = self._mapper
        m.SetScalarModeToUsePointFieldData()
        m.ScalarVisibilityOn()
        self._mode = "baked" if self.baked else "lit"
        self.actor.GetProperty().SetBackfaceCulling(
            self._mode == "baked" and (self._preview.cull if self.previewing else self._plan.cull))
        if self._mode == "baked":
            m.SetInputData(self._preview.mesh if self.previewing else self.mesh)
            self.actor.GetProperty().LightingOff()
            self.actor.GetProperty().SetAmbient(0.0)
            self.actor.GetProperty().SetDiffuse(1.0)
            m.SelectColorArray("shade")
            m.SetColorModeToDirectScalars()
            self._shaded_for = None
        else:
            self.previewing = False
            m.SetInputConnection(self._normals.GetOutputPort())
            if self.textured and not self.heat_map:
                m.ScalarVisibilityOff()
            elif self.heat_map:
                m.SelectColorArray("weights")
                m.SetColorModeToMapScalars()
            else:
                m.SelectColorArray("rgb")
                m.SetColorModeToDirectScalars()
        m.Modified()

    def _before_render(self, _obj=None, _event=None) -> None:
        """Bake the lighting when the points, the camera or the colouring changed since the last render."""
        if self.mesh is None:
            return
        if self._mode != ("baked" if self.baked else "lit"):
            self._apply_colouring()  # a texture was put on the actor since (the photo part does)
        if self._mode != "baked":
            return
        cam = self.plotter.renderer.GetActiveCamera()
        key = (cam.GetPosition(), cam.GetFocalPoint(), self.heat_map)
        if self._normals_now is not None and key == self._shaded_for:
            return
        drawn, normals, idx = self.mesh, self._vertex_normals, slice(None)
        if self.previewing:
            drawn, normals, idx = self._preview.mesh, self._preview.normals, self._preview.indices
        only = None  # the vertices to shade again: all of them, or (same camera and colouring) where normals changed
        if self._normals_now is None:
            self._normals_now = normals(np.asarray(drawn.points))
            if key == self._shaded_for and normals.changed is not None:
                only = normals.changed
        src = idx  # the face's vertices whose colours are lit
        if only is not None:
            src = self._preview.indices[only] if self.previewing else only
        if self.heat_map:
            base = heat_colours(np.asarray(self.mesh.point_data["weights"])[src], self._heat_table)
        else:
            base = np.asarray(self.mesh.point_data["rgb"])[src]
        out = drawn.point_data["shade"]
        if only is None:
            shade(base, self._normals_now, key[0], key[1], self.material, out=out)
        elif len(only):
            out[only] = shade(base, self._normals_now[:, only], key[0], key[1], self.material)
        if only is None or len(only):
            drawn.GetPointData().GetArray("shade").Modified()
        self._shaded_for = key

    def render(self) -> None:
        self.render_count += 1
        self.plotter.render()

    def render_still(self, multi_samples: int = 8) -> np.ndarray:
        """One anti-aliased frame as an RGB image (for screenshots); interaction stays at 0 samples."""
        rw = self.plotter.render_window
        old = rw.GetMultiSamples()
        rw.SetMultiSamples(multi_samples)
        try:
            self.plotter._render()
            img = self.plotter.screenshot(return_img=True)
        finally:
            rw.SetMultiSamples(old)
        return img

    # -- picking -------------------------------------------------------------------------------
    def pick_vertex(self, x: int, y: int) -> int:
        """The mesh vertex under display position (x, y) (VTK's origin: bottom left), or -1.

        The ray goes through the pixel's centre: through its corner, the middle column of a front view lies in
        the face's plane of symmetry, along the midline's edges, and VTK's test can miss both triangles of an
        edge there (the pointer on the chin picked the back of the neck)."""
        if self.actor is None:
            return -1
        if not self._picker.Pick(x + 0.5, y + 0.5, 0, self.plotter.renderer):
            return -1
        return int(self._picker.GetPointId())

    def display_to_world(self, x: float, y: float, like: np.ndarray) -> np.ndarray:
        """The world point under display (x, y) at the depth of the world point `like` (a plane facing the camera)."""
        ren = self.plotter.renderer
        ren.SetWorldPoint(*like, 1.0)
        ren.WorldToDisplay()
        z = ren.GetDisplayPoint()[2]
        ren.SetDisplayPoint(x, y, z)
        ren.DisplayToWorld()
        w = ren.GetWorldPoint()
        return np.array(w[:3]) / w[3]

    def world_to_display(self, points: np.ndarray) -> np.ndarray:
        """Display positions (N, 2) (VTK's origin: bottom left) of world points (N, 3)."""
        ren = self.plotter.renderer
        out = np.empty((len(points), 2))
        for i, p in enumerate(np.asarray(points, dtype=float)):
            ren.SetWorldPoint(*p, 1.0)
            ren.WorldToDisplay()
            out[i] = ren.GetDisplayPoint()[:2]
        return out

    def view_plane(self) -> np.ndarray:
        """(2, 3): the camera's right and up directions (the plane the pointer moves in)."""
        cam = self.plotter.renderer.GetActiveCamera()
        forward = np.array(cam.GetFocalPoint()) - np.array(cam.GetPosition())
        up = np.array(cam.GetViewUp(), dtype=float)
        right = np.cross(forward, up)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return np.vstack([right, up / np.linalg.norm(up)])

    def _style_press(self, _obj, _event) -> None:
        iren = self.plotter.iren.interactor
        pos = self._event_position()
        handler = self.drag_handler if iren.GetShiftKey() else self.point_handler
        if handler is not None and handler.begin(*pos):
            self._handler_drag = handler
            return
        self._style.OnLeftButtonDown()

    def _style_move(self, _obj, _event) -> None:
        if self._handler_drag:
            self._handler_drag.move(*self._event_position())
            return
        self._style.OnMouseMove()

    def _style_release(self, _obj, _event) -> None:
        if self._handler_drag:
            handler, self._handler_drag = self._handler_drag, None
            handler.end()
            self._press_pos = None
            return
        self._style.OnLeftButtonUp()

    def _event_position(self) -> tuple[int, int]:
        return tuple(self.plotter.iren.interactor.GetEventPosition())

    def _on_press(self, _obj, _event) -> None:
        self._press_pos = self._event_position()

    def _on_release(self, _obj, _event) -> None:
        pos = self._event_position()
        if self._press_pos is None:
            return
        if self._press_pos is not None and max(abs(pos[0] - self._press_pos[0]), abs(pos[1] - self._press_pos[1])) < 4:
            vid = self.pick_vertex(*pos)
            if vid >= 0:
                self.picks.clicked.emit(vid)
        self._press_pos = None

    def _on_move(self, _obj, _event) -> None:
        self._hover_pos = self._event_position()
        if not self._hover_timer.isActive():
            self._hover_timer.start()

    def _pick_hover(self) -> None:
        if self._hover_pos is not None:
            self.picks.hovered.emit(self.pick_vertex(*self._hover_pos))

    def close(self) -> None:
        self._hover_timer.stop()
        self.plotter.close()
