"""Photo faces: how long building, deforming and rendering take (prints figures; not a test).

    xvfb-run -a python tests/benchmarks/bench_photo.py

Uses the demo photo's points on a synthetic 512 x 512 picture (no scikit-image needed).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from codec.faps import FAPS

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from muscles.photo.face import load_photo_face  # noqa: E402
from muscles.photo.render import PhotoRenderer, render_photo  # noqa: E402
from muscles.photo.scene import PhotoDeformer, PhotoScene, photo_face_mesh, photo_rig, pose_vector  # noqa: E402
from tests.test_photo import DEMO, noise_image  # noqa: E402


def timed(fn, repeat: int) -> float:
    t0 = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t0) / repeat


def main() -> None:
    photo = load_photo_face(DEMO)
    photo.set_image(noise_image())
    t0 = time.perf_counter()
    fm = photo_face_mesh(photo)
    t1 = time.perf_counter()
    rig = photo_rig(fm)
    d = PhotoDeformer(fm, rig)
    t2 = time.perf_counter()
    scene = PhotoScene(photo, fm, rig, d)
    print(f"wireframe: {fm.photo_mesh.n_points} vertices, {len(fm.photo_mesh.triangles)} triangles "
          f"(+{len(fm.points) - fm.photo_mesh.n_points} mouth-interior vertices)")
    print(f"build wireframe + groups: {1000 * (t1 - t0):.0f} ms; rig + deformer: {1000 * (t2 - t1):.0f} ms")
    joy = pose_vector(scene, "joy").astype(float)
    print(f"deform (joy, with the fold guard): {1000 * timed(lambda: d.deform(joy), 200):.2f} ms per frame")
    strong = np.zeros(68)
    strong[30] = 1800  # far beyond what a photo can show: both guards work
    print(f"deform (clamped frame): {1000 * timed(lambda: d.deform(strong), 50):.2f} ms per frame")
    print("fold-free range of single FAPs (the guard clamps beyond; standard limit in brackets):")
    for n in (3, 12, 59, 6, 31, 33, 35, 19, 21, 41):
        lo, hi = d.safe_range(n)
        f = FAPS[n - 1]
        print(f"  {n:2d} {f.name:22s} {max(lo, f.min_value):7.0f} .. {min(hi, f.max_value):6.0f}"
              f"   [{f.min_value} .. {f.max_value}]")
    render_photo(scene, joy, size=(512, 512))  # warm up VTK
    print(f"render 512x512 off screen (new plotter each still): "
          f"{1000 * timed(lambda: render_photo(scene, joy, size=(512, 512)), 5):.0f} ms per still")
    pts = d.deform(joy)
    for msaa in (False, True):
        with PhotoRenderer(fm, (512, 512), msaa=msaa) as r:
            r.render(pts)
            ms = 1000 * timed(lambda r=r: r.render(pts), 20)
        print(f"PhotoRenderer 512x512 frame (points in place, msaa {'on' if msaa else 'off'}): {ms:.1f} ms")


if __name__ == "__main__":
    main()
