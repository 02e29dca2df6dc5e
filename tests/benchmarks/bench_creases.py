"""How sharply the skin beside the mouth bends in a pose: a measure of creases no fold check sees.

Run: ``python tests/benchmarks/bench_creases.py [--face F] [--brows] [POSE ...]``. A pose is a library name
(``CH``, ``joy``) or ``name=value,name=value`` FAPs. For each it prints the five largest rises, in degrees, of
the angle between neighbouring skin triangles (their normals' angle, posed minus rest) on the skin beside the
mouth corners (within 22 mm of 8.3/8.4 in height, 14 mm across, not the lips nor the mouth's inside), or with
``--brows`` on the skin from the lower lids' points (3.3/3.4) to 15 mm above the middle brows' (4.3/4.4), and
where the largest lies. A crease shows as a rise of 20° and more over one edge; a smooth bend spreads over many.
Default poses: CH, oh, ou, RR and both corners drawn in by 110 alone; with ``--brows`` the expressions.
"""

from __future__ import annotations

import argparse

import numpy as np

from codec.faps import fap_vector
from muscles.cli.face import named_pose
from muscles.deform import Deformer
from muscles.rig_build import load_face_and_rig

STRETCH_IN = ",".join(f"stretch_{s}_cornerlip{o}=-110" for s in "lr" for o in ("", "_o"))


def corner_edges(face, rig, brows: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The skin triangles beside the corners (or round the eyes and brows) and their pairs sharing an edge."""
    p = np.asarray(face.points)
    keep = np.zeros(len(p), dtype=bool)
    keep[rig.groups["skin"]] = True
    for g in ("upper_lip", "lower_lip", "mouth_interior"):
        keep[rig.groups.get(g, [])] = False
    fp = rig.feature_points
    if brows:
        lo, hi = p[fp["3.3"], 1], p[fp["4.3"], 1] + 15
        keep &= (p[:, 1] > lo) & (p[:, 1] < hi) & (p[:, 2] > p[fp["3.7"], 2] - 15)
    else:
        c = p[fp["8.3"]]
        keep &= (np.abs(p[:, 1] - c[1]) < 22) & (np.abs(np.abs(p[:, 0]) - abs(c[0])) < 14) & (p[:, 2] > c[2] - 12)
    tri = np.asarray(face.triangles)
    tri = tri[keep[tri].all(axis=1)]
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    t = np.tile(np.arange(len(tri)), 3)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, t = e[order], t[order]
    same = np.all(e[1:] == e[:-1], axis=1)
    return tri, np.column_stack([t[:-1][same], t[1:][same]])


def bend(points: np.ndarray, tri: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    n = np.cross(points[tri[:, 1]] - points[tri[:, 0]], points[tri[:, 2]] - points[tri[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n[pairs[:, 0]], n[pairs[:, 1]]), -1.0, 1.0)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--face", default=None, help="a face name or rig path (default: the built-in head)")
    ap.add_argument("--brows", action="store_true", help="the skin round the eyes and brows, not the mouth corners")
    ap.add_argument("poses", nargs="*")
    args = ap.parse_args()
    face, rig = load_face_and_rig(args.face)
    d = Deformer(face, rig)
    tri, pairs = corner_edges(face, rig, args.brows)
    rest = bend(d.points0, tri, pairs)
    c = d.points0[rig.feature_points["4.3" if args.brows else "8.3"]]
    where = "round the eyes and brows" if args.brows else "beside the mouth corners"
    print(f"face {face.name}: {len(pairs)} edges {where}")
    default = ["joy", "sadness", "anger", "fear", "disgust", "surprise"] if args.brows else ["CH", "oh", "ou", "RR",
                                                                                             STRETCH_IN]  # fmt: skip
    for pose in args.poses or default:
        faps = fap_vector({k: float(v) for k, v in (s.split("=") for s in pose.split(","))}) if "=" in pose \
            else named_pose(pose)  # fmt: skip
        rise = bend(d.deform(faps), tri, pairs) - rest
        top = np.argsort(-rise)[:5]
        at = d.points0[tri[pairs[top[0]]]].reshape(-1, 3).mean(axis=0)
        label = "corners drawn in by 110" if pose == STRETCH_IN else pose
        print(f"{label:26s} {' '.join(f'{r:5.1f}' for r in rise[top])}  (largest at |x| {abs(at[0]):.1f} mm, "
              f"{at[1] - c[1]:+.1f} mm from the {'middle brows' if args.brows else 'corners'}' height)")  # fmt: skip


if __name__ == "__main__":
    main()
