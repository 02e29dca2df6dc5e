"""Render a photo face through pyvista: the picture texture-mapped onto its deformed wireframe.

Each vertex keeps its neutral texture coordinate (where it sat in the photo), so moving a vertex drags
the picture content with it. Behind the wireframe lies the mouth interior: a strip between the upper
and lower rims of the lip seam, dark red at the lips and near black in the middle, so an opened mouth
shows a cavity and not the background. The camera is a parallel projection framed on the face's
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


def texture_coords(photo_mesh) -> np.ndarray:
    """(N,2) texture coordinates of the neutral wireframe (u right, v up, 0..1 over the image)."""
    w, h = photo_mesh.size
    p = photo_mesh.points
    return np.column_stack([(p[:, 0] + 0.5) / w, 1.0 - (p[:, 1] + 0.5) / h])


def cavity_strip(points_model: np.ndarray, seam_upper: np.ndarray, seam_lower: np.ndarray, depth: float = -1.0):
    """Points (3S,3), triangles and colours of the mouth interior between the two rims of the seam."""
    up = points_model[seam_upper].copy()
    lo = points_model[seam_lower].copy()
    mid = 0.5 * (up + lo)
    pts = np.vstack([up, mid, lo])
    pts[:, 2] = depth
    s = len(seam_upper)
    tris = []
    for row in (0, 1):
        a0, b0 = row * s, (row + 1) * s
        for i in range(s - 1):
            tris.append([a0 + i, b0 + i, a0 + i + 1])
            tris.append([a0 + i + 1, b0 + i, b0 + i + 1])
    colours = np.vstack(
        [np.tile(CAVITY_RIM, (s, 1)), np.tile(CAVITY_DEEP, (s, 1)), np.tile(CAVITY_RIM, (s, 1))]
    ).astype(np.uint8)
    return pts, np.asarray(tris, dtype=np.int64), colours


def _view_box(scene) -> tuple[float, float, float, float]:
    w, h = scene.photo.image().shape[1], scene.photo.image().shape[0]
    if scene.photo.view is not None:
        return scene.photo.view
    return (-0.5, -0.5, w - 0.5, h - 0.5)  # pixel centres at integers: the picture's outer edges


def render_photo(scene, faps: np.ndarray, size: tuple[int, int] | None = None, plotter=None) -> np.ndarray:
    """The photo face in the pose ``faps`` as an (H, W, 3) uint8 image, rendered off screen."""
    import pyvista as pv  # noqa: PLC0415

    pm = scene.face.photo_mesh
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

    mesh = pv.PolyData(pts.copy(), _faces(scene.face.triangles))
    mesh.active_texture_coordinates = texture_coords(pm)
    tex = pv.Texture(np.ascontiguousarray(scene.photo.image()))
    tex.interpolate = True
    cpts, ctri, ccol = cavity_strip(pts, pm.seam_upper, pm.seam_lower)
    cav = pv.PolyData(cpts, _faces(ctri))
    cav.point_data["rgb"] = ccol

    own = plotter is None
    if own:
        plotter = pv.Plotter(off_screen=True, window_size=list(size))
    plotter.set_background("black")
    plotter.add_mesh(cav, scalars="rgb", rgb=True, lighting=False, show_scalar_bar=False)
    plotter.add_mesh(mesh, texture=tex, lighting=False)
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
