"""The mouth-corner and eye-corner figure of docs/face.md: `python tools/make_builtin_mouth_figures.py SUFFIX`.

Writes docs/img/builtin_mouth{SUFFIX}.png: four rows of three close-ups of the built-in head. Rows: viseme
aa, viseme oh, open_jaw 600 (each straight on, from 25° below and from 30° to the side: where one looks into
the mouth's corners), then the eyes (the left eye's inner corner open, both lids closed, the inner corner
from 30° to the side). Run under Xvfb:
`xvfb-run -a -s "-screen 0 1920x1080x24" python tools/make_builtin_mouth_figures.py _after`
(``--face RIG`` for another face, as `_before` was made on the face before its mouth and eyes were closed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from codec.faps import fap_vector  # noqa: E402
from muscles.cli.face import named_pose  # noqa: E402
from muscles.deform import Deformer  # noqa: E402
from muscles.faces.generator.render import view_image  # noqa: E402
from muscles.rig_build import load_face_and_rig  # noqa: E402

IMG = ROOT / "docs" / "img"
SIZE = (420, 340)
#: (name, azimuth, elevation) of the three mouth views
MOUTH_VIEWS = (("front", 0.0, 3.0), ("below", 0.0, -25.0), ("30° yaw", 30.0, 3.0))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("suffix", nargs="?", default="")
    ap.add_argument("--face", default=None)
    ap.add_argument("--out", default=str(IMG))
    a = ap.parse_args(argv)
    from PIL import Image, ImageDraw  # noqa: PLC0415

    face, rig = load_face_and_rig(a.face)
    d = Deformer(face, rig)
    fps = face.fp_positions()

    def faps(**vals: float) -> np.ndarray:
        return fap_vector(vals)

    def tile(points: np.ndarray, az: float, el: float, focal: np.ndarray, dist: float, label: str) -> np.ndarray:
        img = Image.fromarray(view_image(face, points, az, el, focal, dist, SIZE))
        ImageDraw.Draw(img).text((8, 6), label, fill=(0, 0, 0))
        return np.asarray(img)

    mw = max(fps["8.3"][0] - fps["8.4"][0], 1e-6)
    rows = []
    for name, pose in (("aa", named_pose("aa")), ("oh", named_pose("oh")), ("open_jaw 600", faps(open_jaw=600))):
        pts = d.deform(pose, head=False)
        mouth = 0.5 * (pts[face.feature_points["2.2"]] + pts[face.feature_points["2.3"]])
        rows.append([tile(pts, az, el, mouth, 2.9 * mw, f"{name}, {view}") for view, az, el in MOUTH_VIEWS])
    corner = fps["3.11"] + np.array([4.0, 0.0, 0.0])  # the left eye's inner corner, a little towards the eye
    eyes = 0.5 * (fps["3.5"] + fps["3.6"])
    closed = d.deform(faps(close_t_l_eyelid=1024, close_t_r_eyelid=1024, close_b_l_eyelid=0, close_b_r_eyelid=0),
                      head=False)  # fmt: skip
    rows.append([tile(face.points, 0.0, 3.0, corner, 1.1 * mw, "inner eye corner, front"),
                 tile(closed, 0.0, 3.0, eyes, 2.6 * mw, "eyes closed (close_t 1024)"),
                 tile(face.points, -30.0, 3.0, corner, 1.1 * mw, "inner eye corner, 30° yaw")])  # fmt: skip
    out = Path(a.out) / f"builtin_mouth{a.suffix}.png"
    Image.fromarray(np.vstack([np.hstack(r) for r in rows])).save(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
