"""`fba render --photo PHOTOFACE.json --pose NAME[,NAME...] OUT.png [--size WxH]`, headless (and sequences).

One pose gives one still. Several poses give a row of stills with captions, the layout of the paper's
Figure 3 (original; mouth corners up with inner brows raised; mouth corners down with inner brows raised):

    fba render --photo assets/photo/astronaut.json --pose neutral,joy,sadness docs/img/photo_figure3.png

A caption says what the pose does, read from its FAP values (`describe_pose`), so it cannot disagree
with the picture. `python -m muscles.cli.photo` takes the same arguments where `fba` is not installed.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from codec.atomic import atomic_write
from codec.errors import FbaError
from codec.faps import fap
from muscles.cli.console import check_output
from muscles.photo.face import PhotoFaceError
from muscles.photo.scene import PhotoClampWarning, PhotoScene, photo_scene, pose_vector

#: (FAP names, what a positive value does, what a negative value does), in caption order.
_WORDS = (
    (("raise_l_cornerlip", "raise_r_cornerlip", "raise_l_cornerlip_o", "raise_r_cornerlip_o"),
     "mouth corners up", "mouth corners down"),
    (("raise_l_i_eyebrow", "raise_r_i_eyebrow"), "inner brows raised", "inner brows lowered"),
    (("open_jaw",), "jaw open", "jaw open"),
    (("raise_l_o_eyebrow", "raise_r_o_eyebrow"), "outer brows raised", "outer brows lowered"),
    (("close_t_l_eyelid", "close_t_r_eyelid"), "eyes narrowed", "eyes widened"),
    (("lower_t_midlip", "lower_t_midlip_o"), "upper lip lowered", "upper lip raised"),
)  # fmt: skip


def describe_pose(name: str, faps: np.ndarray) -> str:
    """A caption such as "joy: mouth corners up, inner brows raised" from the pose's FAP values."""
    if not np.any(faps):
        return f"{name}: the photograph as it is" if name == "neutral" else f"{name}: no motion"
    parts = []
    for names, up, down in _WORDS:
        v = sum(int(faps[fap(n).number - 1]) for n in names)
        if v:
            parts.append(up if v > 0 else down)
    return f"{name}: " + (", ".join(parts) if parts else "other FAPs")


def parse_size(value) -> tuple[int, int] | None:
    """None, an int, (w, h) or 'WxH' / 'N' -> (w, h); PhotoFaceError for anything else."""
    if value is None:
        return None
    try:
        if isinstance(value, int | float):
            w = h = int(value)
        elif isinstance(value, list | tuple) and len(value) == 2:
            w, h = int(value[0]), int(value[1])
        else:
            text = str(value).lower()
            w, h = (int(t) for t in text.split("x", 1)) if "x" in text else (int(text), int(text))
    except ValueError:
        raise PhotoFaceError(f"--size {value!r}: expected WIDTHxHEIGHT in pixels, e.g. 512x512") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise PhotoFaceError(f"--size {value!r}: width and height must be 16..8192 pixels")
    return w, h


def _font(size: int):
    from PIL import ImageFont  # noqa: PLC0415  (pillow comes with imageio)

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # pillow < 10.1: the fixed bitmap font
        return ImageFont.load_default()


def _wrap(draw, text: str, font, width: int) -> list[str]:
    """Break a caption between words so that each line fits the tile."""
    words = text.replace(" ", " \0").split("\0")
    lines, line = [], ""
    for w in words:
        trial = line + w
        if line and draw.textlength(trial.rstrip(), font=font) > width:
            lines.append(line.rstrip())
            line = w
        else:
            line = trial
    lines.append(line.rstrip())
    return lines


def _caption_strip(width: int, text: str, line_height: int, n_lines: int | None = None) -> np.ndarray:
    """White strip with the caption centred, wrapped onto as many lines as it needs (or n_lines)."""
    from PIL import Image, ImageDraw  # noqa: PLC0415

    font = _font(max(10, int(line_height * 0.7)))
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    lines = _wrap(probe, text, font, width - 10)
    rows = max(len(lines), n_lines or 0)
    img = Image.new("RGB", (width, rows * line_height + line_height // 3), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    for i, line in enumerate(lines):
        x = (width - draw.textlength(line, font=font)) / 2
        draw.text((x, line_height // 6 + i * line_height), line, fill=(20, 20, 20), font=font)
    return np.asarray(img)


def caption_lines(width: int, text: str, line_height: int) -> int:
    from PIL import Image, ImageDraw  # noqa: PLC0415

    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    return len(_wrap(probe, text, _font(max(10, int(line_height * 0.7))), width - 10))


def figure(scene: PhotoScene, names: Sequence[str], size: tuple[int, int] | None = None) -> np.ndarray:
    """Stills of the poses side by side, each with its caption (letters (a), (b), ... as in the paper)."""
    from muscles.photo.render import render_photo  # noqa: PLC0415

    stills, labels = [], []
    for i, name in enumerate(names):
        faps = pose_vector(scene, name)
        stills.append(render_photo(scene, faps, size=size))
        labels.append(f"({chr(ord('a') + i)}) {describe_pose(name, faps)}")
    w = stills[0].shape[1]
    line = max(22, stills[0].shape[0] // 16)
    rows = max(caption_lines(w, t, line) for t in labels)
    tiles = [np.vstack([img, _caption_strip(w, t, line, rows)]) for img, t in zip(stills, labels)]
    gap = np.full((tiles[0].shape[0], 8, 3), 255, dtype=np.uint8)
    row = [tiles[0]]
    for t in tiles[1:]:
        row += [gap, t]
    return np.hstack(row)


def render_cli(args) -> int:
    """Render one pose (a still) or several (a captioned row) of a photo face to an image file."""
    import imageio.v3 as iio  # noqa: PLC0415

    from muscles.photo.render import render_photo  # noqa: PLC0415

    paths = list(getattr(args, "paths", None) or [])
    if len(paths) == 2 and Path(paths[0]).suffix.lower() in (".fap", ".fba"):
        return render_sequence_cli(args, paths[0], paths[1])
    out = getattr(args, "output", None) or getattr(args, "out", None)
    if out is None and paths:
        out = paths[-1]
    if out is None:
        raise PhotoFaceError("fba render --photo: an output image path is needed")
    suffix = Path(out).suffix.lower()
    if suffix not in (".png", ".jpg", ".jpeg"):
        raise PhotoFaceError(f"{out}: a photo face renders to a .png or .jpg image, not {suffix or 'no suffix'}")
    check_output(out, (".png", ".jpg", ".jpeg"), "a photo still")  # its folder too, before any work
    names = [n.strip() for n in (getattr(args, "pose", None) or "neutral").split(",") if n.strip()]
    size = parse_size(getattr(args, "size", None))
    scene = photo_scene(args.photo)
    scene.deformer.warn = True
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PhotoClampWarning)
        if len(names) == 1:
            image = render_photo(scene, pose_vector(scene, names[0]), size=size)
        else:
            image = figure(scene, names, size)
    for w in caught:
        print(f"fba render: {w.message}", file=sys.stderr)
    atomic_write(out, iio.imwrite("<bytes>", image, extension=suffix))
    print(f"wrote {out} ({image.shape[1]}x{image.shape[0]}, pose {', '.join(names)})")
    return 0


def render_sequence_cli(args, src: str, out: str) -> int:
    """`fba render --photo FACE.json IN.(fap|fba) OUT.(mp4|folder)`: the sequence on the photo, frame by frame.

    Through `muscles.render.render_sequence` (its atomic MP4/PNG writing); the face carries
    ``renderer_class`` (`PhotoRenderer`) for a renderer that looks for it, else it is drawn with its vertex
    colours.
    """
    from codec.files import load_sequence  # noqa: PLC0415
    from muscles.photo.render import still_size  # noqa: PLC0415
    from muscles.render import check_output as check_render_output  # noqa: PLC0415
    from muscles.render import render_sequence  # noqa: PLC0415

    check_render_output(out, getattr(args, "overwrite", False))
    seq = load_sequence(src)
    scene = photo_scene(args.photo)
    w, h = still_size(scene.face, parse_size(getattr(args, "size", None)))
    size = (w + w % 2, h + h % 2)  # video encoders want even sizes
    ok = render_sequence(seq, scene.deformer, out, size=size, overwrite=getattr(args, "overwrite", False))
    print(f"wrote {out}: {len(seq)} frames at {float(seq.fps):g} fps, {size[0]}x{size[1]}" if ok else "cancelled")
    return 0 if ok else 1


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m muscles.cli.photo", description=__doc__.split("\n")[0])
    p.add_argument("photo", metavar="PHOTOFACE.json")
    p.add_argument("output", metavar="OUT.png")
    p.add_argument("--pose", default="neutral", help="a pose, or several separated by commas (a figure)")
    p.add_argument("--size", help="WxH of each still (default: the view, at least 512 px on its long side)")
    args = p.parse_args(argv)
    try:
        return render_cli(args)
    except FbaError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
