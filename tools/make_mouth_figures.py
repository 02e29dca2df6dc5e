"""The mouth and jaw figures of docs/muscles.md: `python tools/make_mouth_figures.py [SUFFIX] [--face RIG]`.

Writes docs/img/mouth_aa{SUFFIX}.png (the mouth at viseme aa, close up, from the front and three-quarter)
and docs/img/jaw_profile{SUFFIX}.png (open_jaw 600 in profile, neutral beside it). Run under Xvfb:
`xvfb-run -a -s "-screen 0 1920x1080x24" python tools/make_mouth_figures.py _after`.
With ``--grid NAME``: docs/img/NAME{SUFFIX}.png instead, the mouth close up from the front in the poses people
look at most (aa, oh, E, surprise, joy, anger, PP, FF), each labelled. With ``--corners NAME``:
docs/img/NAME{SUFFIX}.png, the mouth at oh, ou, CH and joy beside its left corner close up, each labelled with
its flipped triangles (`fba face check`'s count), for the ICT head's mouth corners (docs/muscles.md).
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
from muscles.faces.generator.render import view_image  # noqa: E402
from muscles.rig_build import load_face_and_rig  # noqa: E402

IMG = ROOT / "docs" / "img"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("suffix", nargs="?", default="")
    ap.add_argument("--face", default=None)
    ap.add_argument("--out", default=str(IMG))
    ap.add_argument("--grid", default=None, help="write the mouth in eight poses as NAME{SUFFIX}.png")
    ap.add_argument("--corners", default=None, help="oh, ou, CH, joy and a corner close up: NAME{SUFFIX}.png")
    a = ap.parse_args(argv)
    import imageio.v3 as iio  # noqa: PLC0415

    face, rig = load_face_and_rig(a.face)
    d = Deformer(face, rig)
    fps = face.fp_positions()
    if a.grid:
        return _grid(face, d, fps, Path(a.out) / f"{a.grid}{a.suffix}.png")
    if a.corners:
        return _corners(face, rig, d, fps, Path(a.out) / f"{a.corners}{a.suffix}.png", a.suffix.strip("_"))
    mouth = (fps["2.2"] + fps["2.3"]) / 2 - np.array([0.0, 8.0, 0.0])
    aa = d.deform(named_pose("aa"))
    size = max(fps["8.3"][0] - fps["8.4"][0], 1e-6)
    dist = size * 4.2
    size = (700, 600)
    tiles = [view_image(face, aa, 0.0, 3.0, mouth, dist, size), view_image(face, aa, 35.0, 8.0, mouth, dist, size)]
    out = Path(a.out)
    iio.imwrite(out / f"mouth_aa{a.suffix}.png", np.hstack(tiles))
    jaw = np.zeros(68)
    jaw[fap("open_jaw").index] = 600
    # the lower face and the neck, in profile: chin, under-chin and throat
    head_c = np.array([0.0, fps["2.1"][1] + 20.0, 0.5 * (fps["2.1"][2] + fps["10.1"][2])])
    hd = (fps["11.4"][1] - fps["2.1"][1]) * 2.6
    tiles = [view_image(face, p, 90.0, 2.0, head_c, hd, size) for p in (face.points, d.deform(jaw))]
    iio.imwrite(out / f"jaw_profile{a.suffix}.png", np.hstack(tiles))
    print(f"wrote {out}/mouth_aa{a.suffix}.png and jaw_profile{a.suffix}.png")
    return 0


GRID = ("aa", "oh", "E", "surprise", "joy", "anger", "PP", "FF")


def _grid(face, d, fps, out: Path) -> int:
    """The mouth from the front, close up, in the `GRID` poses: two rows of four labelled tiles."""
    import imageio.v3 as iio  # noqa: PLC0415
    from PIL import Image, ImageDraw  # noqa: PLC0415

    mouth = (fps["2.2"] + fps["2.3"]) / 2 - np.array([0.0, 3.0, 0.0])
    dist = 2.6 * max(fps["8.3"][0] - fps["8.4"][0], 1e-6)
    tiles = []
    for name in GRID:
        img = Image.fromarray(
            view_image(face, d.deform(named_pose(name), head=False), 0.0, 3.0, mouth, dist, (500, 400))
        )
        ImageDraw.Draw(img).text((10, 8), name, fill=(0, 0, 0))
        tiles.append(np.asarray(img))
    iio.imwrite(out, np.vstack([np.hstack(tiles[:4]), np.hstack(tiles[4:])]))
    print(f"wrote {out}")
    return 0


def _corners(face, rig, d, fps, out: Path, label: str) -> int:
    """oh, ou, CH and joy: the mouth from the front and its left corner (2.4) close up, from 20° to the side."""
    from PIL import Image, ImageDraw  # noqa: PLC0415

    from muscles.faces.check import FaceChecker  # noqa: PLC0415

    ck = FaceChecker(d)
    mouth = (fps["2.2"] + fps["2.3"]) / 2 - np.array([0.0, 3.0, 0.0])
    width = max(fps["8.3"][0] - fps["8.4"][0], 1e-6)
    tiles = []
    for name in ("oh", "ou", "CH", "joy"):
        v = named_pose(name)
        pts = d.deform(v, head=False)
        whole = Image.fromarray(view_image(face, pts, 0.0, 3.0, mouth, 2.4 * width, (480, 360)))
        flips = ck.defects(d.deform(v)).flipped
        ImageDraw.Draw(whole).text((8, 6), f"{label}: {name}  ({flips} flipped triangles)", fill=(0, 0, 0))
        corner = pts[rig.feature_points["2.4"]] + np.array([1.0, 0.0, 0.0])
        close = Image.fromarray(view_image(face, pts, 20.0, 5.0, corner, 0.9 * width, (360, 360)))
        ImageDraw.Draw(close).text((8, 6), "left corner, 20 deg", fill=(0, 0, 0))
        tiles.append(np.hstack([np.asarray(whole), np.asarray(close)]))
    Image.fromarray(np.vstack([np.hstack(tiles[:2]), np.hstack(tiles[2:])])).save(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
