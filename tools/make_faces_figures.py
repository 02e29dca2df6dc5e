"""Make docs/img/faces_joy.png: one FAP frame (joy) on the default face and on two calibrated faces, and
docs/img/faces_import.png: a user mesh (made here: the default head reshaped and decimated, written as OBJ
with a feature-point file) imported and posed.

Every step goes through the `fba` command line, as a user would run it:

    fba face features base.txt                    # the default face's feature points
    (edit them: here, two made-up faces in code)  # calibration targets
    fba face calibrate wide.txt wide.json         # FDP calibration -> rig + face
    fba render --pose joy --face wide.json OUT    # the same joy frame on each face

Run from the project root under a display (xvfb-run -a python tools/make_faces_figures.py). Needs ImageMagick
for the side-by-side montage.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "img" / "faces_joy.png"
OUT_IMPORT = ROOT / "docs" / "img" / "faces_import.png"


def fba(*args: str) -> None:
    cmd = [sys.executable, "-m", "muscles.cli", *args]
    print("$ fba " + " ".join(args), flush=True)
    subprocess.run(cmd, check=True, cwd=ROOT)


def read_points(path: Path) -> dict[str, np.ndarray]:
    sys.path.insert(0, str(ROOT))
    from muscles.faces.featurefile import read_feature_points  # noqa: PLC0415

    return dict(read_feature_points(path).coords)


def write_points(path: Path, pts: dict[str, np.ndarray]) -> None:
    from muscles.faces.featurefile import FeaturePoints, write_feature_points  # noqa: PLC0415

    write_feature_points(path, FeaturePoints.from_coords(pts))


def shift(pts: dict[str, np.ndarray], ids: str, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0,
          mirror: bool = True) -> None:
    """Move the listed points; with ``mirror``, x moves away from the middle on both sides."""
    for k in ids.split():
        p = pts[k]
        sx = np.sign(p[0]) if mirror and abs(p[0]) > 1e-6 else 1.0
        pts[k] = p + [sx * dx, dy, dz]


def wide_face(base: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A broad, short face: eyes apart, wide mouth and nose, broad jaw, short chin."""
    p = {k: v.copy() for k, v in base.items()}
    shift(p, "3.1 3.2 3.3 3.4 3.5 3.6 3.7 3.8 3.9 3.10 3.11 3.12 3.13 3.14 4.1 4.2 4.3 4.4 4.5 4.6", dx=4.0)
    shift(p, "8.3 8.4 2.4 2.5", dx=6.0)
    shift(p, "8.5 8.6 8.7 8.8 2.6 2.7 2.8 2.9 8.9 8.10", dx=3.0)
    shift(p, "9.1 9.2 9.4 9.5", dx=4.0)
    shift(p, "2.13 2.14 5.1 5.2 5.3 5.4", dx=9.0)
    shift(p, "2.1 2.10 2.11 2.12", dy=7.0)
    shift(p, "2.11 2.12", dx=5.0)
    return p


def long_face(base: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A narrow, long face: high forehead, long nose, long chin, eyes and mouth closer together."""
    p = {k: v.copy() for k, v in base.items()}
    shift(p, "11.1 11.2 11.3 11.4 11.5", dy=10.0)
    shift(p, "3.1 3.2 3.3 3.4 3.5 3.6 3.7 3.8 3.9 3.10 3.11 3.12 3.13 3.14", dx=-2.5)
    shift(p, "4.1 4.2 4.3 4.4 4.5 4.6", dx=-2.0, dy=3.0)
    shift(p, "9.3 9.12", dy=-3.0, dz=7.0)
    shift(p, "9.1 9.2 9.4 9.5 9.15", dy=-4.0, dz=2.0)
    shift(p, "8.3 8.4 2.4 2.5", dx=-4.0)
    shift(p, "2.1 2.10 2.11 2.12", dy=-12.0, dz=3.0)
    shift(p, "2.13 2.14 5.1 5.2 5.3 5.4", dx=-6.0)
    return p


def make_user_mesh(work: Path) -> tuple[Path, Path]:
    """Another head for the import figure: wider cheeks, longer nose, a bent jaw line, the skin decimated to 60%."""
    from muscles.faces.mesh import load_face  # noqa: PLC0415

    face = load_face()

    def reshape(p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(p)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        nose = 6.0 * np.exp(-(x**2 + (y + 20) ** 2) / 400)
        return np.c_[x * (1.08 + 0.0009 * np.clip(-y, 0, None)), y * 0.96, z + nose]

    import pyvista as pv  # noqa: PLC0415

    # decimate the skin only: VTK's decimation turns the thin teeth slabs into spikes
    whole = face.to_polydata().triangulate().connectivity("all")
    labels = np.asarray(whole.point_data["RegionId"])
    skin_id = int(np.bincount(labels).argmax())
    pieces = [whole.extract_points(labels == r, adjacent_cells=False).extract_surface() for r in np.unique(labels)]
    pieces = [pc.decimate(0.4) if r == skin_id else pc for r, pc in zip(np.unique(labels), pieces, strict=True)]
    mesh = pv.merge(pieces).extract_surface().triangulate()
    mesh.points = reshape(np.asarray(mesh.points))
    mesh_file = work / "user_head.obj"
    mesh.save(mesh_file)
    write_points(work / "user_head.txt", {k: reshape(face.fp_position(k))[0] for k in face.fp_positions()})
    return mesh_file, work / "user_head.txt"


def label(png: Path, caption: str, out: Path) -> str:
    """The image with ``caption`` centred in a 36-pixel strip below it (pillow: no ImageMagick needed)."""
    from PIL import Image, ImageDraw, ImageFont  # noqa: PLC0415

    img = Image.open(png).convert("RGB")
    canvas = Image.new("RGB", (img.width, img.height + 36), "#292b30")
    canvas.paste(img, (0, 0))
    draw = ImageDraw.Draw(canvas)
    font = ImageFont.load_default(size=22)
    draw.text(((img.width - draw.textlength(caption, font=font)) / 2, img.height + 6), caption, fill="#e0e0e0",
              font=font)  # fmt: skip
    canvas.save(out)
    return str(out)


def side_by_side(pngs: list[str], out: Path) -> None:
    from PIL import Image  # noqa: PLC0415

    imgs = [Image.open(p).convert("RGB") for p in pngs]
    canvas = Image.new("RGB", (sum(i.width for i in imgs), max(i.height for i in imgs)), "#292b30")
    x = 0
    for i in imgs:
        canvas.paste(i, (x, 0))
        x += i.width
    canvas.save(out)


def import_figure(work: Path) -> None:
    mesh_file, fp_file = make_user_mesh(work)
    rig = work / "user_head.json"
    fba("face", "import", str(mesh_file), str(fp_file), str(rig))
    sheet = work / "import.png"
    fba("render", "--pose", "neutral,joy,surprise,aa", "--size", "360x450", "--face", str(rig), str(sheet))
    tmp = OUT_IMPORT.with_suffix(".tmp.png")
    caption = "an imported mesh (the default head reshaped, its skin decimated to 60%): neutral, joy, surprise, aa"
    label(sheet, caption, tmp)
    tmp.replace(OUT_IMPORT)
    print(f"wrote {OUT_IMPORT}")


def main() -> int:
    work = Path(tempfile.mkdtemp(prefix="faces_figure."))
    try:
        import_figure(work)
        base_file = work / "base.txt"
        fba("face", "features", str(base_file))
        base = read_points(base_file)
        faces = {"default": None}
        for name, make in (("wide", wide_face), ("long", long_face)):
            targets = work / f"{name}.txt"
            write_points(targets, make(base))
            rig = work / f"{name}.json"
            fba("face", "calibrate", str(targets), str(rig))
            faces[name] = rig
        shots = []
        for name, rig in faces.items():
            png = work / f"{name}.png"
            args = ["render", "--pose", "joy", "--size", "480x600", str(png)]
            fba(*(args + (["--face", str(rig)] if rig else [])))
            shots.append(png)
        captions = {"default": "default face", "wide": "calibrated: wide", "long": "calibrated: long"}
        labels = [label(png, captions[name], work / f"{name}_l.png") for name, png in zip(faces, shots, strict=True)]
        tmp = OUT.with_suffix(".tmp.png")
        side_by_side(labels, tmp)
        tmp.replace(OUT)
        print(f"wrote {OUT}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
