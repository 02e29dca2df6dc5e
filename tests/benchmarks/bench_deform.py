"""Deformation time per frame against vertex count: the default face and subdivided versions of it.

Run: ``python tests/benchmarks/bench_deform.py [--levels 2] [--repeat 200]``. Prints, per mesh, the time
of one `Deformer.deform` for three kinds of frame: muscles only (a typical expression, every translation FAP
the face supports), muscles + eye rotations and lid sliding, and everything including a head rotation (which
moves every vertex). Each subdivision splits every triangle in four (edge midpoints), so the vertex count
grows about fourfold while the feature points keep their vertices; the rig is rebuilt from the new mesh.
Targets (issue 4): <= 1 ms per frame on the default face, <= 15 ms at 100k vertices, linear growth. The
ICT-FaceKit head (26,719 vertices, issue 12: <= 1 ms per frame) is timed too when its files are here.

``--face ict-facekit`` times the ICT head alone, ``--face built-in`` the default face and its subdivisions
alone (default: both). ``--shortest`` times single frames instead (``--repeat`` of them per kind, five
rounds) and prints the shortest: on a machine shared with other work the mean says more about that work
than about the frame, the shortest frame is the least disturbed one.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from codec.faps import FAPS
from muscles.deform import Deformer
from muscles.faces.mesh import FaceMesh, load_face
from muscles.rig_build import build_rig


def subdivide(face: FaceMesh) -> FaceMesh:
    """Split each triangle into four; a midpoint joins a group when both ends of its edge are in it."""
    tri = face.triangles
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(edges, axis=0, return_inverse=True)
    n = face.n_vertices
    mids = n + inv.reshape(3, -1).T  # (M,3): midpoint ids of edges 01, 12, 20
    points = np.vstack([face.points, (face.points[uniq[:, 0]] + face.points[uniq[:, 1]]) / 2])
    colors = np.vstack([face.colors, ((face.colors[uniq[:, 0]].astype(int) + face.colors[uniq[:, 1]]) // 2)])
    a, b, c = tri.T
    m01, m12, m20 = mids.T
    tris = np.vstack([np.column_stack(t) for t in ((a, m01, m20), (m01, b, m12), (m20, m12, c), (m01, m12, m20))])
    groups = {}
    for g, ids in face.groups.items():
        member = np.zeros(n, dtype=bool)
        member[ids] = True
        both = member[uniq[:, 0]] & member[uniq[:, 1]]
        groups[g] = np.concatenate([ids, n + np.nonzero(both)[0]]).astype(np.int64)
    return FaceMesh(points, tris.astype(np.int64), colors.astype(np.uint8), groups, dict(face.feature_points),
                    dict(face.virtual_points), dict(face.missing), f"{face.name}-sub", dict(face.pivots))  # fmt: skip


FRAME_KINDS = ("muscles", "+eyes", "+head")


def frames(d: Deformer) -> dict[str, np.ndarray]:
    muscles = np.zeros(68)
    for f in FAPS[2:]:
        if f.number in d.supported_faps and not f.is_rotation and f.number not in (27, 28, 29, 30):
            muscles[f.index] = 0.2 * f.max_value
    eyes = muscles.copy()
    for n in (23, 24, 25, 26):
        eyes[n - 1] = 15000
    head = eyes.copy()
    for n in (48, 49, 50):
        head[n - 1] = 12000
    return {"muscles": muscles, "+eyes": eyes, "+head": head}


def time_frame(d: Deformer, v: np.ndarray, repeat: int, shortest: bool = False) -> float:
    d.deform(v)
    if shortest:
        best = np.inf
        for _ in range(5 * repeat):
            t0 = time.perf_counter()
            d.deform(v)
            best = min(best, time.perf_counter() - t0)
        return best * 1e3
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(repeat):
            d.deform(v)
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best * 1e3


def ict_face() -> FaceMesh | None:
    """The ICT-FaceKit head when its files are here (the scanned head with teeth, tongue, eyes and lashes)."""
    from codec.errors import FbaError  # noqa: PLC0415
    from muscles.faces.ict import load_ict_face  # noqa: PLC0415

    try:
        return load_ict_face()
    except FbaError:
        return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=2, help="subdivision levels beyond the default face")
    ap.add_argument("--repeat", type=int, default=200)
    ap.add_argument("--shortest", action="store_true", help="the shortest single frame, not the mean")
    ap.add_argument("--face", choices=("both", "built-in", "ict-facekit"), default="both", help="which faces to time")
    args = ap.parse_args()
    face = load_face()
    rows = []
    print(f"{'vertices':>9s} {'nnz':>9s} {'build s':>8s} " + " ".join(f"{k + ' ms':>11s}" for k in FRAME_KINDS))
    for level in range(args.levels + 1 if args.face != "ict-facekit" else 0):
        t0 = time.perf_counter()
        d = Deformer(face, build_rig(face))
        build = time.perf_counter() - t0
        rep = max(5, args.repeat // (4**level))
        times = {k: time_frame(d, v, rep, args.shortest) for k, v in frames(d).items()}
        rows.append((face.n_vertices, times))
        print(f"{face.n_vertices:9d} {d.matrix.nnz:9d} {build:8.2f} " + " ".join(f"{t:11.3f}" for t in times.values()))
        if level < args.levels:
            face = subdivide(face)
    ict = ict_face() if args.face != "built-in" else False
    if ict is False:
        pass
    elif ict is None:
        print("ict-facekit: not here (fba face get ict-facekit, or FBA_STUDIO_DATA=../shared/fixtures/ict-facekit)")
    else:
        t0 = time.perf_counter()
        d = Deformer(ict, build_rig(ict))
        build = time.perf_counter() - t0
        times = {k: time_frame(d, v, args.repeat, args.shortest) for k, v in frames(d).items()}
        print(f"{ict.n_vertices:9d} {d.matrix.nnz:9d} {build:8.2f} " + " ".join(f"{t:11.3f}" for t in times.values())
              + "  (ict-facekit; target <= 1 ms per frame)")  # fmt: skip
    if len(rows) > 1:
        n = np.array([r[0] for r in rows], dtype=float)
        for key in rows[0][1]:
            t = np.array([r[1][key] for r in rows])
            slope, icpt = np.polyfit(n, t, 1)
            per100k = slope * 1e5 + icpt
            print(f"{key:8s}: {slope * 1e6:.3f} ms per million vertices + {icpt:.3f} ms "
                  f"(fit); at 100k vertices {per100k:.2f} ms; ratio largest/smallest per vertex "
                  f"{(t[-1] / n[-1]) / (t[0] / n[0]):.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
