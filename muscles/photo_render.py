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


def _view_box(scene) -> tuple[float, float, float, float]:
    w, h = scene.photo.image().shape[1], scene.photo.image().shape[0]
    if scene.photo.view is not None:
        return scene.photo.view
    return (-0.5, -0.5, w - 0.5, h - 0.5)  # pixel centres at integers: the picture's outer edges


def render_photo(scene, faps: np.ndarray, size: tuple[int, int] | None = None, plotter=None) -> np.ndarray:
    """The photo face in the pose ``faps`` as an (H, W, 3) uint8 image, rendered off screen."""
    import pyvista as pv  # noqa: PLC0415

    pts = np.asarray(scene.deformer.deform(np.asarray(faps)), dtype=np.float64)
    x0, y0, x1, y1 = _view_box(scene)
    vw, vh = x1 - x0, y1 - y0
    if size is None:
        scale = max(1.0, 512.0 / max(vw, vh))
        size = (int(round(vw * scale)), int(round(vh * scale)))
    else:
        # keep the view's aspect: fit the requested box
        s = min(size[0] / vw, size[1] / vh)
        size = (max(2, int(round(vw * s))), max(2, int(round(vh * s))))

    mesh, tex = textured_polydata(scene.face, pts)

    own = plotter is None
    if own:
        plotter = pv.Plotter(off_screen=True, window_size=list(size))
    plotter.set_background("black")
    plotter.add_mesh(mesh, texture=tex, scalars="rgb", rgb=True, lighting=False, show_scalar_bar=False)
    cam = plotter.camera
    cx, cy = (x0 + x1) / 2.0, -(y0 + y1) / 2.0
    cam.parallel_projection = True
    cam.focal_point = (cx, cy, 0.0)
    cam.position = (cx, cy, 1000.0)
    cam.up = (0.0, 1.0, 0.0)
    cam.parallel_scale = vh / 2.0
    cam.clipping_range = (1.0, 2000.0)
    try:
        img = plotter.screenshot(return_img=True)
    finally:
        if own:
            plotter.close()
    return np.asarray(img)[:, :, :3].copy()
