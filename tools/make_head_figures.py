"""The chin and neck figure of docs/face.md: `python tools/make_head_figures.py [SUFFIX] [--face FACE]`.

Writes docs/img/head_neck{SUFFIX}.png, two rows of four: the head from the front, three-quarter, profile and
behind; the under-chin and throat from below, the jaw line three-quarter, the jaw open 600 in profile, the
head turned 30° (yaw) seen from below. Run under Xvfb:
`xvfb-run -a -s "-screen 0 1920x1080x24" python tools/make_head_figures.py _after`.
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
from muscles.deform import Deformer  # noqa: E402
from muscles.faces.generator.render import view_image  # noqa: E402
from muscles.rig_build import load_face_and_rig  # noqa: E402

IMG = ROOT / "docs" / "img"
SIZE = (480, 520)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("suffix", nargs="?", default="")
    ap.add_argument("--face", default=None, help="a face .npz or rig file instead of the default face")
    ap.add_argument("--out", default=str(IMG))
    a = ap.parse_args(argv)
    import imageio.v3 as iio  # noqa: PLC0415

    face, rig = load_face_and_rig(a.face)
    d = Deformer(face, rig)
    fps = face.fp_positions()

    def pose(**vals: float) -> np.ndarray:
        return d.deform(fap_vector(vals))

    p0 = face.points
    head = np.array([0.0, fps["2.1"][1] + 80.0, 10.0])
    chin = np.array([0.0, fps["2.1"][1] - 15.0, 40.0])
    far, near = 900.0, 420.0
    deg30 = 30 * np.pi / 180 / 1e-5  # head_yaw is in AU (1e-5 rad)
    rows = [
        [view_image(face, p0, 0, 4, head, far, SIZE), view_image(face, p0, 38, 6, head, far, SIZE),
         view_image(face, p0, 90, 2, head, far, SIZE), view_image(face, p0, 160, 5, head, far, SIZE)],
        [view_image(face, p0, 0, -45, chin, near, SIZE), view_image(face, p0, 40, -20, chin, near, SIZE),
         view_image(face, pose(open_jaw=600), 75, -10, chin, near, SIZE),
         view_image(face, pose(head_yaw=deg30), 20, -30, chin, near * 1.2, SIZE)],
    ]  # fmt: skip
    out = Path(a.out) / f"head_neck{a.suffix}.png"
    iio.imwrite(out, np.vstack([np.hstack(r) for r in rows]))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
