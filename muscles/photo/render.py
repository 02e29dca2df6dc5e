"""Render a photo face through pyvista: the picture texture-mapped onto its deformed wireframe.

Each vertex keeps its neutral texture coordinate (where it sat in the photo), so moving a vertex drags
the picture content with it. The photo FaceMesh also holds the mouth interior (a strip between the upper
and lower rims of the lip seam, just behind the picture), coloured dark red at the lips and near black in
the middle through vertex colours that modulate a white texel, so an opened mouth shows a cavity.
The camera is a parallel projection framed on the face's
``view`` (or the whole image), lighting off, so an undeformed render reproduces the photo.
"""

from __future__ import annotations

import numpy as np

#: Mouth interior colours (RGB): at the lips, and deep inside.
CAVITY_RIM = (92, 38, 40)
CAVITY_DEEP = (22, 8, 10)


def _faces(tri: np.ndarray) -> np.ndarray:
    tri = np.asarray(tri, dtype=np.int64)
    return np.hstack([np.full((len(tri), 1), 3, np.int64), tri]).ravel()


def textured_polydata(face_mesh, points: np.ndarray | None = None):
    """A pyvista mesh of a photo FaceMesh (cavity included) with texture coordinates and colours, and its texture."""
    import pyvista as pv  # noqa: PLC0415

    tex = face_mesh.texture
    pts = face_mesh.points if points is None else points
    mesh = pv.PolyData(np.asarray(pts, dtype=np.float64).copy(), _faces(face_mesh.triangles))
    mesh.active_texture_coordinates = tex.tcoords
    mesh.point_data["rgb"] = tex.colors
    texture = pv.Texture(np.ascontiguousarray(tex.image))
    texture.interpolate = True
    texture.repeat = False
    return mesh, texture


def view_box(face_mesh) -> tuple[float, float, float, float]:
    """The crop a render shows: the photo face's ``view``, or the whole picture (pixel edges)."""
    photo = face_mesh.photo
    if photo.view is not None:
        return photo.view
    h, w = photo.image().shape[:2]
    return (-0.5, -0.5, w - 0.5, h - 0.5)  # pixel centres at integers: the picture's outer edges


def still_size(face_mesh, size: tuple[int, int] | None) -> tuple[int, int]:
    """The image size of a still: the view's aspect, fitted in ``size`` (default: 512 px on its long side)."""
    x0, y0, x1, y1 = view_box(face_mesh)
    vw, vh = x1 - x0, y1 - y0
    if size is None:
        scale = max(1.0, 512.0 / max(vw, vh))
        return int(round(vw * scale)), int(round(vh * scale))
    s = min(size[0] / vw, size[1] / vh)
    return max(2, int(round(vw * s))), max(2, int(round(vh * s)))


class PhotoRenderer:
    """Renders one photo face's frames off screen at a fixed size: one plotter, the mesh updated in place.

    The same shape as `muscles.render.FaceRenderer` (``render(points)``, ``close()``, a context manager), so
    a sequence renderer can use it for a face that has a ``texture`` (`photo_face_mesh` sets
    ``renderer_class`` to this class). The view is fitted inside ``size``, centred, black around it.
    """

    def __init__(self, face, size: tuple[int, int] | None = None, msaa: bool = True) -> None:
        import pyvista as pv  # noqa: PLC0415

        self.face = face
        self.size = tuple(size) if size is not None else still_size(face, None)
        self.plotter = pv.Plotter(off_screen=True, window_size=list(self.size))
        self.plotter.set_background("black")
        if msaa:
            self.plotter.enable_anti_aliasing("msaa", multi_samples=4)
        self.mesh, tex = textured_polydata(face)
        self.plotter.add_mesh(self.mesh, texture=tex, scalars="rgb", rgb=True, lighting=False, show_scalar_bar=False)
        x0, y0, x1, y1 = view_box(face)
        vw, vh = x1 - x0, y1 - y0
        aspect = self.size[0] / self.size[1]
        cam = self.plotter.camera
        cx, cy = (x0 + x1) / 2.0, -(y0 + y1) / 2.0
        cam.parallel_projection = True
        cam.focal_point = (cx, cy, 0.0)
        cam.position = (cx, cy, 1000.0)
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = max(vh, vw / aspect) / 2.0
        cam.clipping_range = (1.0, 2000.0)

    def render(self, points: np.ndarray | None = None) -> np.ndarray:
        """One (H, W, 3) uint8 image of the face at ``points`` (model axes; the neutral face by default)."""
        self.mesh.points[:] = self.face.points if points is None else points
        self.mesh.GetPoints().Modified()
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(return_img=True))[:, :, :3].copy()

    def close(self) -> None:
        self.plotter.close()

    def __enter__(self) -> "PhotoRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render_photo(scene, faps: np.ndarray, size: tuple[int, int] | None = None) -> np.ndarray:
    """The photo face in the pose ``faps`` as an (H, W, 3) uint8 image (the view's aspect kept), off screen."""
    pts = np.asarray(scene.deformer.deform(np.asarray(faps)), dtype=np.float64)
    with PhotoRenderer(scene.face, still_size(scene.face, size), msaa=False) as r:
        return r.render(pts)
