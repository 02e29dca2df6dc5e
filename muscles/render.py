"""Off-screen rendering of poses and sequences: pyvista off_screen, per-vertex colours, smooth shading.

One `FaceRenderer` keeps one plotter and one mesh and only writes new points into it per frame (no actor is
rebuilt). Multisampling is on for stills and video (on software GL it dominates the frame time, see
../shared/design/FACE.md; interactive views leave it off). The camera is fixed, framing the face from its
feature points, so every frame of a video and every pose of a contact sheet is shot the same way.

Videos are written through imageio-ffmpeg (the ffmpeg binary shipped inside that package) to a temporary
file in the target folder and renamed when complete; PNG frames are written to a temporary folder and
renamed into place. A cancelled, failed or interrupted render leaves no partial file under the target name,
and never deletes what it did not create (`check_output`). Outputs get the user's normal file mode
(codec.atomic).
"""

from __future__ import annotations

import os
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from codec.errors import FbaError
from codec.sequence import FapSequence

DEFAULT_SIZE = (640, 800)  # width, height: portrait, like a head
BACKGROUND = (0.16, 0.17, 0.19)


class RenderError(FbaError):
    """Rendering could not produce its output (bad size, unwritable target, ffmpeg failure)."""


def parse_size(text: str) -> tuple[int, int]:
    """'640x800' -> (640, 800); both even (video encoders need that) and 16..8192."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise RenderError(f"size {text!r}: expected WIDTHxHEIGHT, e.g. 640x800") from None
    for v, what in ((w, "width"), (h, "height")):
        if not 16 <= v <= 8192 or v % 2:
            raise RenderError(f"size {text!r}: {what} must be an even number of pixels in 16..8192")
    return w, h


def camera_for(face, aspect: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(position, focal point, view angle) framing the face: forehead to chin and cheek to cheek, from +z."""
    fps = face.fp_positions()
    wanted = ("11.1", "4.5", "4.6", "5.3", "5.4", "2.10", "2.11", "2.12", "2.13", "2.14", "8.3", "8.4")
    front = [fps[k] for k in wanted if k in fps]
    pts = np.array(front) if len(front) >= 4 else face.points
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    height = (hi[1] - lo[1]) * 1.35
    width = (hi[0] - lo[0]) * 1.5
    view_angle = 20.0
    half = max(height, width / max(aspect, 1e-6)) / 2
    dist = half / np.tan(np.radians(view_angle / 2))
    focal = np.array([centre[0], centre[1], hi[2] - 0.35 * (hi[2] - lo[2])])
    return focal + np.array([0.0, 0.0, dist]), focal, view_angle


def offscreen_gl_without_display() -> None:
    """With no X11/Wayland display, have VTK open its off-screen EGL window directly.

    Off-screen rendering needs no display: VTK tries X first, then falls back to EGL (Mesa's software
    rasteriser on a machine without a GPU) and writes the same pictures, but prints a coloured "bad X server
    connection" warning. Choosing EGL up front (VTK_DEFAULT_OPENGL_WINDOW, read when a window is made) skips
    the attempt and the warning; a value the user set is kept."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


class FaceRenderer:
    """Renders one face's poses off screen. Use as a context manager, or call close()."""

    def __init__(self, face, size: tuple[int, int] = DEFAULT_SIZE, msaa: bool = True) -> None:
        import pyvista as pv  # noqa: PLC0415  (heavy; only rendering needs it)

        offscreen_gl_without_display()
        self.face = face
        self.size = (int(size[0]), int(size[1]))
        self.plotter = pv.Plotter(off_screen=True, window_size=list(self.size))
        self.plotter.set_background(BACKGROUND)
        if msaa:
            self.plotter.enable_anti_aliasing("msaa", multi_samples=8)
        self.mesh = face.to_polydata()
        actor = self.plotter.add_mesh(
            self.mesh, scalars="rgb", rgb=True, smooth_shading=True, specular=0.15, specular_power=12,
            diffuse=0.85, ambient=0.18, show_scalar_bar=False,
        )  # fmt: skip
        # smooth_shading renders a copy of the mesh that carries its own normals (its points may be ours or
        # not): each frame must refresh that copy, or every frame is shaded with the first one's normals
        self._shown = actor.mapper.dataset
        ids = self._shown.point_data.get("vtkOriginalPointIds")
        self._shown_ids = None if ids is None else np.asarray(ids, dtype=np.int64)
        pos, focal, angle = camera_for(face, self.size[0] / self.size[1])
        self.plotter.camera.position = tuple(pos)
        self.plotter.camera.focal_point = tuple(focal)
        self.plotter.camera.up = (0.0, 1.0, 0.0)
        self.plotter.camera.view_angle = angle
        self.plotter.camera.clipping_range = (1.0, 5000.0)
        self._light()

    def _light(self) -> None:
        import pyvista as pv  # noqa: PLC0415

        self.plotter.remove_all_lights()
        key = pv.Light(position=(300, 350, 900), focal_point=(0, 0, 0), intensity=0.85, light_type="scene light")
        fill = pv.Light(position=(-500, 0, 500), focal_point=(0, 0, 0), intensity=0.35, light_type="scene light")
        top = pv.Light(position=(0, 800, 200), focal_point=(0, 0, 0), intensity=0.25, light_type="scene light")
        for light in (key, fill, top):
            self.plotter.add_light(light)

    def render(self, points: "np.ndarray | None" = None) -> np.ndarray:
        """One image (H, W, 3) uint8 of the face at ``points`` (the neutral face by default)."""
        pts = self.face.points if points is None else points
        self.mesh.points[:] = pts
        normals = self.mesh.compute_normals(cell_normals=False, split_vertices=False,
                                            consistent_normals=False).point_data["Normals"]  # fmt: skip
        shown, ids = self._shown, self._shown_ids
        if shown is not self.mesh:
            if not np.shares_memory(shown.points, self.mesh.points):
                shown.points[:] = pts if ids is None else pts[ids]
            shown.point_data["Normals"][:] = normals if ids is None else normals[ids]
        else:
            shown.point_data["Normals"] = normals
        self.mesh.Modified()
        shown.Modified()
        self.plotter.render()
        img = self.plotter.screenshot(return_img=True)
        return np.ascontiguousarray(img[:, :, :3])

    def set_colors(self, rgb: "np.ndarray | None" = None) -> None:
        """Per-vertex colours (N, 3) uint8 for the next renders (a heat map); None: the face's own."""
        rgb = self.face.colors if rgb is None else np.asarray(rgb, dtype=np.uint8)
        for ds, ids in ((self.mesh, None), (self._shown, self._shown_ids)):
            ds.point_data["rgb"][:] = rgb if ids is None else rgb[ids]
            ds.Modified()

    def close(self) -> None:
        self.plotter.close()

    def __enter__(self) -> "FaceRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render_pose(face, points: "np.ndarray | None" = None, size: tuple[int, int] = DEFAULT_SIZE,
                msaa: bool = True) -> np.ndarray:  # fmt: skip
    """A single still of the face at ``points`` (neutral by default)."""
    with FaceRenderer(face, size, msaa) as r:
        return r.render(points)


def write_png(path: "str | os.PathLike[str]", image: np.ndarray) -> None:
    """Write an image as PNG atomically."""
    import imageio.v3 as iio  # noqa: PLC0415

    from codec.atomic import atomic_write  # noqa: PLC0415

    atomic_write(path, iio.imwrite("<bytes>", image, extension=".png"))


VIDEO_SUFFIXES = (".mp4",)
FRAME_NAME = "frame_{:05d}.png"
_FRAME_RE = re.compile(r"frame_\d{5}\.png")
SUPPORTED_OUTPUTS = "OUT.mp4 (a video) or a folder of PNG frames (a name with no extension, or an existing folder)"


def output_kind(out: "str | os.PathLike[str]") -> str:
    """'video' or 'frames' for an output name; a RenderError listing the supported ones for anything else."""
    text = os.fspath(out)
    p = Path(text)
    if p.suffix.lower() in VIDEO_SUFFIXES:
        return "video"
    if p.is_dir() or not p.suffix or text.endswith(os.sep):
        return "frames"
    raise RenderError(f"{text}: unknown output type {p.suffix!r}; fba render writes {SUPPORTED_OUTPUTS}")


def check_output(out: "str | os.PathLike[str]", overwrite: bool = False) -> str:
    """Check everything about a render's output that can be checked before rendering; returns its kind.

    A render never deletes what it did not create: a folder that holds anything is refused unless
    ``overwrite``, and then only its frame_NNNNN.png files are replaced.
    """
    kind = output_kind(out)
    target = Path(out)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise RenderError(f"{target}: folder {parent} does not exist")
    if kind == "video" and target.is_dir():
        raise RenderError(f"{target}: is a folder, not a video file")
    if kind == "frames" and target.exists():
        if not target.is_dir():
            raise RenderError(f"{target}: exists and is not a folder")
        if not overwrite and any(target.iterdir()):
            raise RenderError(f"{target}: the folder is not empty; choose a new or empty folder, or give --overwrite "
                              "to replace its frame_NNNNN.png files (nothing else in it is touched)")
    return kind


class _Cancelled(Exception):
    pass


def render_sequence(
    seq: FapSequence,
    deformer,
    out: "str | os.PathLike[str]",
    size: tuple[int, int] = DEFAULT_SIZE,
    resolver=None,
    progress: Callable[[int, int], None] | None = None,
    cancel: Callable[[], bool] | None = None,
    msaa: bool = True,
    overwrite: bool = False,
) -> bool:
    """Render every frame of ``seq`` to an MP4 (``out`` ends in .mp4) or a folder of PNGs (see `check_output`).

    progress(done, total) is called after each frame; cancel() returning True stops the render and removes
    what was written. Returns True when the output is complete, False when cancelled.
    """
    from muscles.resolve import FrameResolver  # noqa: PLC0415

    kind = check_output(out, overwrite)
    resolver = resolver if resolver is not None else FrameResolver()
    target = Path(out)
    renderer = getattr(deformer.face, "renderer_class", FaceRenderer)  # a photo face draws its texture

    def frames():
        state = resolver.new_state()
        with renderer(deformer.face, size, msaa) as r:
            for i in range(len(seq)):
                if cancel is not None and cancel():
                    raise _Cancelled
                yield i, r.render(deformer.deform(resolver.resolve(seq, i, state)))
                if progress is not None:
                    progress(i + 1, len(seq))

    gen = frames()
    try:
        if kind == "video":
            _write_video(target, gen, float(seq.fps))
        else:
            _write_frames(target, gen, len(seq))
    except _Cancelled:
        return False
    finally:
        gen.close()  # closes the renderer at once, whatever stopped the loop
    return True


def _write_video(target: Path, frames, fps: float) -> None:
    import imageio.v2 as iio2  # noqa: PLC0415

    from codec.atomic import atomic_output  # noqa: PLC0415

    with atomic_output(target, suffix=".tmp.mp4") as tmp:
        try:
            writer = iio2.get_writer(tmp, fps=fps, codec="libx264", quality=8, macro_block_size=2,
                                     ffmpeg_log_level="error", pixelformat="yuv420p")  # fmt: skip
        except (OSError, RuntimeError) as e:
            raise RenderError(f"{target}: cannot start the video encoder: {_without(e, tmp, target)}") from None
        try:
            for _, img in frames:
                writer.append_data(img)
        except (OSError, RuntimeError) as e:
            raise RenderError(f"{target}: the video encoder failed: {_without(e, tmp, target)}") from None
        finally:
            try:
                writer.close()
            except Exception:  # noqa: BLE001  (closing a half-written stream on the way out; the file is removed)
                pass


def _write_frames(target: Path, frames, total: int) -> None:
    """PNGs into a fresh folder beside the target, then renamed into place: the whole folder when the target
    is new, else frame by frame (the target's other files stay; its frames beyond ``total`` are this
    renderer's from a longer render, and go)."""
    import imageio.v3 as iio  # noqa: PLC0415

    from codec.atomic import temp_folder  # noqa: PLC0415

    tmp = temp_folder(target)
    try:
        for i, img in frames:
            try:
                iio.imwrite(tmp / FRAME_NAME.format(i), img)
            except OSError as e:
                raise RenderError(f"{target}: cannot write frame {i}: {e.strerror or e}") from None
        if not target.exists():
            os.replace(tmp, target)
            return
        mine = {FRAME_NAME.format(i) for i in range(total)}
        for name in sorted(mine):
            os.replace(tmp / name, target / name)
        for old in target.iterdir():
            if _FRAME_RE.fullmatch(old.name) and old.name not in mine and old.is_file():
                old.unlink()
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _without(e: BaseException, tmp: Path, target: Path) -> str:
    """An encoder's message with the temporary file's name replaced by the target's."""
    return str(e).replace(str(tmp), str(target)).strip().splitlines()[-1] if str(e).strip() else type(e).__name__
