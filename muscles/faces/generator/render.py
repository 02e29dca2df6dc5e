"""Render the default face's neutral pose for the docs: `python -m muscles.faces.generator.render [FACE.npz] [OUTDIR]`.

Writes face_front.png, face_three_quarter.png and face_profile.png (smooth shading, per-vertex colours,
8x multisampling) with pyvista off-screen; run under Xvfb where there is no display
(`xvfb-run -a -s "-screen 0 1920x1080x24" python -m muscles.faces.generator.render`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from muscles.faces.mesh import FaceMesh, load_face

DOCS_IMG = Path(__file__).resolve().parents[3] / "docs" / "img"

#: view name -> (azimuth of the camera about +y in degrees, 0 = in front; elevation in degrees)
VIEWS = {"front": (0.0, 4.0), "three_quarter": (38.0, 6.0), "profile": (90.0, 2.0)}


def view_image(face: FaceMesh, points: "np.ndarray | None", az: float, el: float, focal, distance: float,
               size: tuple[int, int], view_angle: float = 20.0) -> np.ndarray:
    """One RGB image of the face (at ``points``, or neutral) seen from azimuth ``az`` / elevation ``el``
    (degrees) at ``distance`` mm from ``focal``: the docs' figures share this camera and lighting."""
    import pyvista as pv  # noqa: PLC0415

    mesh = face.to_polydata()
    if points is not None:
        mesh.points = points
    mesh = mesh.compute_normals(split_vertices=False, consistent_normals=False, auto_orient_normals=False)
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    pl.set_background((0.93, 0.93, 0.95))
    pl.add_mesh(mesh, scalars="rgb", rgb=True, smooth_shading=True, specular=0.15, specular_power=12,
                ambient=0.18, diffuse=0.85)  # fmt: skip
    a, e = np.radians(az), np.radians(el)
    direction = np.array([np.sin(a) * np.cos(e), np.sin(e), np.cos(a) * np.cos(e)])
    pl.camera.focal_point = tuple(focal)
    pl.camera.position = tuple(np.asarray(focal, dtype=float) + distance * direction)
    pl.camera.up = (0.0, 1.0, 0.0)
    pl.camera.view_angle = view_angle
    pl.enable_anti_aliasing("msaa", multi_samples=8)
    img = pl.screenshot(return_img=True)[:, :, :3]
    pl.close()
    return img


def render_views(face: FaceMesh, outdir: Path, size: tuple[int, int] = (900, 1000), zoom: float = 1.0,
                 views: dict | None = None, points: np.ndarray | None = None) -> list[Path]:  # fmt: skip
    """The neutral (or posed, with ``points``) face from each of ``views`` as face_NAME.png in ``outdir``."""
    from PIL import Image  # noqa: PLC0415

    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    centre = np.array([0.0, -20.0, 20.0])
    for name, (az, el) in (views or VIEWS).items():
        path = outdir / f"face_{name}.png"
        Image.fromarray(view_image(face, points, az, el, centre, 900.0, size, 20.0 / zoom)).save(path)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    face = load_face(args[0] if args else None)
    outdir = Path(args[1]) if len(args) > 1 else DOCS_IMG
    for p in render_views(face, outdir):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
