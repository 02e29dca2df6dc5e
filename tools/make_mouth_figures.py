"""The mouth and jaw figures of docs/muscles.md: `python tools/make_mouth_figures.py [SUFFIX] [--face RIG]`.

Writes docs/img/mouth_aa{SUFFIX}.png (the mouth at viseme aa, close up, from the front and three-quarter)
and docs/img/jaw_profile{SUFFIX}.png (open_jaw 600 in profile, neutral beside it). Run under Xvfb:
`xvfb-run -a -s "-screen 0 1920x1080x24" python tools/make_mouth_figures.py _after`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from codec.faps import fap  # noqa: E402
from muscles.cli.face import named_pose  # noqa: E402
from muscles.deform import Deformer  # noqa: E402
from muscles.rig_build import load_face_and_rig  # noqa: E402

IMG = ROOT / "docs" / "img"


def _view(face, points, az: float, el: float, focal, dist: float, size=(700, 600)) -> np.ndarray:
    import pyvista as pv  # noqa: PLC0415

    mesh = face.to_polydata()
    mesh.points = points
    mesh = mesh.compute_normals(split_vertices=False, consistent_normals=False, auto_orient_normals=False)
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    pl.set_background((0.93, 0.93, 0.95))
    pl.add_mesh(mesh, scalars="rgb", rgb=True, smooth_shading=True, specular=0.15, specular_power=12,
                ambient=0.18, diffuse=0.85)  # fmt: skip
    a, e = np.radians(az), np.radians(el)
    direction = np.array([np.sin(a) * np.cos(e), np.sin(e), np.cos(a) * np.cos(e)])
    pl.camera.focal_point = tuple(focal)
    pl.camera.position = tuple(np.asarray(focal) + dist * direction)
    pl.camera.up = (0.0, 1.0, 0.0)
    pl.camera.view_angle = 20.0
    pl.enable_anti_aliasing("msaa", multi_samples=8)
    img = pl.screenshot(return_img=True)[:, :, :3]
    pl.close()
    return img


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("suffix", nargs="?", default="")
    ap.add_argument("--face", default=None)
    ap.add_argument("--out", default=str(IMG))
    a = ap.parse_args(argv)
    import imageio.v3 as iio  # noqa: PLC0415

    face, rig = load_face_and_rig(a.face) if a.face else load_face_and_rig()
    d = Deformer(face, rig)
    fps = face.fp_positions()
    mouth = (fps["2.2"] + fps["2.3"]) / 2 - np.array([0.0, 8.0, 0.0])
    aa = d.deform(named_pose("aa"))
    size = max(fps["8.3"][0] - fps["8.4"][0], 1e-6)
    dist = size * 4.2
    tiles = [_view(face, aa, 0.0, 3.0, mouth, dist), _view(face, aa, 35.0, 8.0, mouth, dist)]
    out = Path(a.out)
    iio.imwrite(out / f"mouth_aa{a.suffix}.png", np.hstack(tiles))
    jaw = np.zeros(68)
    jaw[fap("open_jaw").index] = 600
    # the lower face and the neck, in profile: chin, under-chin and throat
    head_c = np.array([0.0, fps["2.1"][1] + 20.0, 0.5 * (fps["2.1"][2] + fps["10.1"][2])])
    hd = (fps["11.4"][1] - fps["2.1"][1]) * 2.6
    tiles = [_view(face, face.points, 90.0, 2.0, head_c, hd), _view(face, d.deform(jaw), 90.0, 2.0, head_c, hd)]
    iio.imwrite(out / f"jaw_profile{a.suffix}.png", np.hstack(tiles))
    print(f"wrote {out}/mouth_aa{a.suffix}.png and jaw_profile{a.suffix}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
