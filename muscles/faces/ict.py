"""ICT-FaceKit's neutral head as a project face: the kit's 26,719 vertices in the kit's order, in mm.

The kit (USC Institute for Creative Technologies, MIT licence; fetched by `muscles.faces.fetch`) gives one OBJ
in cm with +y up, +z out of the face and +x the face's own left, i.e. the standard's axes: only the unit
changes. Its vertex index ranges name the parts (docs/faces.md lists them). The OBJ is read ``v`` line by
``v`` line (VTK's reader would split the vertices at UV seams and break the correspondence with the kit's
expression shapes). From the ranges and the feature points (`muscles.faces.ict_points`):

* the separate parts come from the ranges and simple geometry: the eyeball of each side (sclera shell and
  the inner iris shell; iris and pupil are the vertices near the gaze axis), the 32 teeth split by jaw, the
  gums split by the tooth they hold and the tongue (inside the lower arch), the lashes by lid;
* the skin's groups (lips, lids, brows, cheeks, nose, chin, jaw, ears, neck, forehead) are laid over from the
  default face by the importer's warp (`muscles.faces.importer.import_face`, driven by all 84 points), so
  the muscle layout's knowledge rules find the groups they name;
* the lacrimal, blend and occlusion shells keep their vertices but are not drawn (they are transparent
  overlays in the kit and would hide the eyes).

The converted face is cached beside the download (``ict-facekit-<key>.face.npz``, the key changing with this
converter and the point table), so it is made once.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from muscles.faces.mesh import FaceMesh, load_face, save_face

NAME = "ict-facekit"
OBJ = "generic_neutral_mesh.obj"
CM_TO_MM = 10.0
N_VERTICES = 26719

#: The kit's vertex index ranges (inclusive), from its README.
RANGES: dict[str, tuple[int, int]] = {
    "face": (0, 9408), "head_neck": (9409, 11247), "mouth_socket": (11248, 13293), "eye_sockets": (13294, 14061),
    "gums_tongue": (14062, 17038), "teeth": (17039, 21450), "eyeball_l": (21451, 23020),
    "eyeball_r": (23021, 24590), "eye_shells": (24591, 25350), "lashes": (25351, 26718),
}  # fmt: skip
IRIS_SHELL = 800  # the last 800 vertices of each eyeball: the inner (iris) shell
IRIS_RADIUS = 5.6  # mm from the gaze axis: an adult iris is about 12 mm across
PUPIL_RADIUS = 2.0

COLORS = {
    "skin": (214, 164, 140), "lips": (178, 92, 92), "brow": (120, 86, 66), "socket": (58, 24, 28),
    "eye_socket": (150, 90, 88), "gums": (176, 84, 92), "tongue": (184, 92, 98), "teeth": (236, 230, 214),
    "sclera": (238, 236, 230), "iris": (72, 98, 126), "pupil": (14, 14, 16), "lashes": (40, 30, 26),
}  # fmt: skip


def _range(name: str) -> np.ndarray:
    a, b = RANGES[name]
    return np.arange(a, b + 1)


def read_points_and_polygons(path: "str | Path") -> tuple[np.ndarray, np.ndarray]:
    """The OBJ's vertices in file order (mm) and its triangles (polygons fanned), through the importer's reader."""
    from muscles.faces.meshes import read_mesh  # noqa: PLC0415

    raw = read_mesh(path)
    if len(raw.points) != N_VERTICES:
        from muscles.faces.fetch import FetchError  # noqa: PLC0415

        raise FetchError(f"{path}: {len(raw.points)} vertices, the kit's neutral head has {N_VERTICES}")
    return raw.points * CM_TO_MM, raw.triangles


def _sphere(q: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares sphere through points: (centre, radius)."""
    a = np.c_[2 * q, np.ones(len(q))]
    s = np.linalg.lstsq(a, (q**2).sum(1), rcond=None)[0]
    return s[:3], float(np.sqrt(s[3] + s[:3] @ s[:3]))


def eye_parts(points: np.ndarray, side: str) -> dict:
    """An eye's pivot (the sclera's centre), gaze axis, and its eyeball, iris and pupil vertices."""
    ids = _range(f"eyeball_{side}")
    sclera, inner = ids[:-IRIS_SHELL], ids[-IRIS_SHELL:]
    centre, _ = _sphere(points[sclera])
    front = inner[points[inner, 2] > points[inner, 2].max() - 1.5]  # the inner shell's rings close at the front
    axis = points[front].mean(0) - centre
    axis /= np.linalg.norm(axis)
    rel = points[ids] - centre
    along = rel @ axis
    radial = np.linalg.norm(rel - np.outer(along, axis), axis=1)
    ahead = along > 0
    return {"pivot": centre, "axis": axis, "eyeball": ids, "iris": ids[ahead & (radial < IRIS_RADIUS)],
            "pupil": ids[ahead & (radial < PUPIL_RADIUS)], "radial": radial, "ahead": ahead}  # fmt: skip


def mouth_parts(points: np.ndarray, triangles: np.ndarray) -> dict[str, np.ndarray]:
    """Teeth by jaw (each tooth is its own piece), gums by the tooth nearest them, the tongue inside the lower arch."""
    from muscles.faces.meshes import component_labels  # noqa: PLC0415

    teeth = _range("teeth")
    lab = component_labels(len(points), triangles)[teeth]
    centre_y = {c: points[teeth[lab == c], 1].mean() for c in np.unique(lab)}
    split = float(np.mean(list(centre_y.values())))  # upper teeth centres lie above, lower ones below
    upper = np.array([centre_y[c] > split for c in lab])
    t_up, t_lo = teeth[upper], teeth[~upper]
    gums = _range("gums_tongue")
    g = points[gums]
    # the lower arch's inner half-width along z, from the lower teeth
    lo = points[t_lo]
    bins = np.linspace(lo[:, 2].min(), lo[:, 2].max(), 12)
    k = np.clip(np.digitize(g[:, 2], bins) - 1, 0, len(bins) - 2)
    half = np.array([np.abs(lo[(lo[:, 2] >= bins[i]) & (lo[:, 2] <= bins[i + 1]), 0]).min(initial=99.0)
                     for i in range(len(bins) - 1)])  # fmt: skip
    floor = float(lo[:, 1].min()) + 9.0  # the floor of the mouth lies below this, the tongue above
    inside = (np.abs(g[:, 0]) < half[k] - 2.0) & (g[:, 2] > lo[:, 2].min() - 25.0)
    behind = (g[:, 2] < lo[:, 2].min()) & (g[:, 2] > lo[:, 2].min() - 25.0) & (np.abs(g[:, 0]) < half.max())
    tongue = (inside | behind) & (g[:, 1] > floor) & (g[:, 1] < split + 6.0)
    d_up = cKDTree(points[t_up]).query(g)[0]
    d_lo = cKDTree(points[t_lo]).query(g)[0]
    gum_up = ~tongue & np.where(np.minimum(d_up, d_lo) < 6.0, d_up < d_lo, g[:, 1] > split)
    return {"teeth_upper": t_up, "teeth_lower": t_lo, "gums_upper": gums[gum_up],
            "gums_lower": gums[~gum_up & ~tongue], "tongue": gums[tongue]}  # fmt: skip


def lash_groups(points: np.ndarray, triangles: np.ndarray, eyes: dict[str, dict]) -> dict[str, np.ndarray]:
    """Each lash piece goes to the lid it grows from: its side by x, upper or lower by its root's height."""
    from muscles.faces.meshes import component_labels  # noqa: PLC0415

    lashes = _range("lashes")
    lab = component_labels(len(points), triangles)[lashes]
    out: dict[str, list[int]] = {f"lashes_{h}_{s}": [] for h in ("upper", "lower") for s in "lr"}
    for c in np.unique(lab):
        ids = lashes[lab == c]
        s = "l" if points[ids, 0].mean() > 0 else "r"
        h = "upper" if points[ids, 1].mean() > eyes[s]["pivot"][1] else "lower"
        out[f"lashes_{h}_{s}"].extend(ids.tolist())
    return {k: np.array(sorted(v), dtype=np.int64) for k, v in out.items()}


def _polyline_y(line: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The height of a left-to-right polyline (K,2 of x, y) at each x (held flat beyond its ends)."""
    order = np.argsort(line[:, 0])
    return np.interp(x, line[order, 0], line[order, 1])


def _mouth_line(points: np.ndarray, fps: dict[str, int]) -> np.ndarray:
    """The mouth line (K,2 of x, y): halfway between the inner contours, from corner to corner."""
    up = np.array([points[fps[i], :2] for i in ("2.5", "2.7", "2.2", "2.6", "2.4")])
    lo = np.array([points[fps[i], :2] for i in ("2.5", "2.9", "2.3", "2.8", "2.4")])
    return (up + lo) / 2


def _above_mouth_line(q: np.ndarray, points: np.ndarray, fps: dict[str, int], margin: float = 6.0) -> np.ndarray:
    """Points (of ``q``) above the mouth line, from the corners' x widened by ``margin`` mm, in front of the ears."""
    line = _mouth_line(points, fps)
    x = q[:, 0]
    near = (x > line[:, 0].min() - margin) & (x < line[:, 0].max() + margin) & (q[:, 2] > points[fps["8.3"], 2] - 25)
    return near & (q[:, 1] >= _polyline_y(line, x))


def lip_groups(points: np.ndarray, skin: np.ndarray, fps: dict[str, int]) -> tuple[np.ndarray, np.ndarray]:
    """The lips from their feature points: skin in front of the mouth corners, between the outer contours,
    split at the mouth line (halfway between the inner contours), so each lip's inner surface stays with it."""
    xy = lambda ids: np.array([points[fps[i], :2] for i in ids])  # noqa: E731
    outer_up = xy(["8.4", "8.6", "8.9", "8.1", "8.10", "8.5", "8.3"])
    outer_lo = xy(["8.4", "8.8", "8.2", "8.7", "8.3"])
    inner_up = xy(["2.5", "2.7", "2.2", "2.6", "2.4"])
    inner_lo = xy(["2.5", "2.9", "2.3", "2.8", "2.4"])
    q = points[skin]
    x, y = q[:, 0], q[:, 1]
    corner_z = min(points[fps["8.3"], 2], points[fps["8.4"], 2])
    left, right = points[fps["8.3"], 0], points[fps["8.4"], 0]
    front = (q[:, 2] > corner_z - 12.0) & (x < left) & (x > right)
    mid = (_polyline_y(inner_up, x) + _polyline_y(inner_lo, x)) / 2
    up = front & (y >= mid) & (y <= _polyline_y(outer_up, x))
    lo = front & (y < mid) & (y >= _polyline_y(outer_lo, x))
    return skin[up], skin[lo]


def split_at_the_slit(points: np.ndarray, tris: np.ndarray, up: np.ndarray, lo: np.ndarray,
                      fps: dict[str, int]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The lips split where the mesh is open between them, not by height: towards the corners each lip's inner
    surface rises above (or dips below) the mouth line, and split by height it went to the other lip, whose
    muscles then pulled that sheet apart from its own lip (folds at the corners; the kit's own jawOpen keeps
    those edges). Around each inner corner (2.4, 2.5) the smallest disc is cut out (1 to 6 mm) that leaves the
    lips two pieces, one with 2.2 and one with 2.3; each vertex of those takes its piece's lip, the discs keep
    their split by height."""
    from scipy.sparse import coo_matrix  # noqa: PLC0415
    from scipy.sparse.csgraph import connected_components  # noqa: PLC0415

    ids = np.union1d(up, lo)
    where = np.full(len(points), -1)
    where[ids] = np.arange(len(ids))
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    corners = points[[fps["2.4"], fps["2.5"]]]
    for radius in np.arange(1.0, 6.01, 0.5):
        cut = (np.linalg.norm(points[ids][:, None] - corners[None], axis=2) < radius).any(axis=1)
        keep = ~cut[where[e[:, 0]]] & ~cut[where[e[:, 1]]] & (where[e[:, 0]] >= 0) & (where[e[:, 1]] >= 0)
        a, b = where[e[keep, 0]], where[e[keep, 1]]
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(ids), len(ids)))
        _, lab = connected_components(graph, directed=False)
        top, bottom = lab[where[fps["2.2"]]], lab[where[fps["2.3"]]]
        if top != bottom:
            upper = np.isin(ids, up)
            upper[~cut & (lab == top)] = True
            upper[~cut & (lab == bottom)] = False
            return ids[upper], ids[~upper]
    return up, lo


def convert(obj_path: "str | Path") -> FaceMesh:
    """The kit's neutral head as a FaceMesh (groups, colours, pivots, the committed feature points)."""
    from muscles.faces.featurefile import FeaturePoints  # noqa: PLC0415
    from muscles.faces.ict_points import FEATURE_POINTS, VIRTUAL_POINTS  # noqa: PLC0415
    from muscles.faces.importer import import_face  # noqa: PLC0415
    from muscles.faces.meshes import RawMesh  # noqa: PLC0415

    points, tris = read_points_and_polygons(obj_path)
    fps = {k: v for k, (v, _why) in FEATURE_POINTS.items()}
    # the default face's closed mouth has the inner lip points of both lips at one place: the warp takes the
    # upper lip's (the kit's lips are apart, so the lower ones are set after it)
    warp_fps = {k: v for k, v in fps.items() if k not in ("2.3", "2.8", "2.9")}
    laid, _report = import_face(RawMesh(str(obj_path), points, tris), FeaturePoints(vertices=warp_fps), name=NAME)
    n = len(points)
    skin = np.concatenate([_range("face"), _range("head_neck")])
    is_skin = np.zeros(n, bool)
    is_skin[skin] = True
    groups: dict[str, np.ndarray] = {}
    for g, ids in laid.groups.items():  # skin groups from the warp, on skin vertices only
        groups[g] = ids[is_skin[ids]]
    groups["skin"] = skin
    groups["upper_lip"], groups["lower_lip"] = split_at_the_slit(points, tris, *lip_groups(points, skin, fps), fps)
    # the warp's jaw and chin end at the mouth line: nothing of the upper lip or above it beside the mouth
    above = skin[_above_mouth_line(points[skin], points, fps)]
    for g in ("jaw", "chin"):
        groups[g] = np.setdiff1d(groups[g], np.union1d(above, groups["upper_lip"]))
    groups["jaw"] = np.union1d(groups["jaw"], groups["lower_lip"])  # as on the default face
    eyes = {s: eye_parts(points, s) for s in "lr"}
    for s, e in eyes.items():
        groups[f"eyeball_{s}"], groups[f"iris_{s}"], groups[f"pupil_{s}"] = e["eyeball"], e["iris"], e["pupil"]
    mouth = mouth_parts(points, tris)
    # the gums are fixed to their teeth: each jaw's gums are part of its rigid teeth group
    groups["teeth_upper"] = np.union1d(mouth["teeth_upper"], mouth["gums_upper"])
    groups["teeth_lower"] = np.union1d(mouth["teeth_lower"], mouth["gums_lower"])
    groups["tongue"] = mouth["tongue"]
    groups["gums_upper"], groups["gums_lower"] = mouth["gums_upper"], mouth["gums_lower"]
    socket = _range("mouth_socket")
    groups["mouth_interior"] = socket
    mouth_line = float(points[fps["2.2"], 1] + points[fps["2.3"], 1]) / 2
    # the socket's floor goes down with the jaw (and the lower teeth inside it)
    groups["jaw"] = np.union1d(groups["jaw"], socket[points[socket, 1] < mouth_line])
    groups["eye_sockets"] = _range("eye_sockets")
    groups["eye_shells"] = _range("eye_shells")
    lashes = lash_groups(points, tris, eyes)
    groups.update(lashes)
    for h in ("upper", "lower"):  # lashes ride on their lids (build_rig attaches lashes_* to eyelid_*)
        for s in "lr":
            groups[f"eyelid_{h}_{s}"] = np.setdiff1d(groups[f"eyelid_{h}_{s}"], lashes[f"lashes_{h}_{s}"])
    groups = {g: np.unique(v).astype(np.int64) for g, v in groups.items()}
    shells = _range("eye_shells")
    drawn = ~np.isin(tris, shells).any(axis=1)
    # the jaw's joint sits just in front of the ears at their middle height (10.9, 10.10: where the ear meets
    # the head in front); the head turns about 7.1, the top of the spine
    ear_front = (points[fps["10.9"]] + points[fps["10.10"]]) / 2
    pivots = {"eye_l": eyes["l"]["pivot"], "eye_r": eyes["r"]["pivot"], "jaw": np.array([0.0, *ear_front[1:]]),
              "head": np.asarray(VIRTUAL_POINTS["7.1"], dtype=np.float64)}  # fmt: skip
    face = FaceMesh(
        points=points,
        triangles=tris[drawn],
        colors=paint(points, tris, groups, eyes),
        groups=groups,
        feature_points=fps,
        virtual_points={k: np.asarray(v, dtype=np.float64) for k, v in VIRTUAL_POINTS.items()},
        missing={},
        name=NAME,
        pivots=pivots,
    )
    face.validate(str(obj_path))
    return face


def _smooth(values: np.ndarray, tris: np.ndarray, rounds: int) -> np.ndarray:
    """Average each vertex with its neighbours ``rounds`` times (soft borders between colour regions)."""
    import scipy.sparse as sp  # noqa: PLC0415

    n = len(values)
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    a = sp.coo_matrix((np.ones(len(e) * 2), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
    a.data[:] = 1.0
    a = a + sp.identity(n, format="csr")
    a = sp.diags(1.0 / np.asarray(a.sum(1)).ravel()) @ a
    for _ in range(rounds):
        values = a @ values
    return values


def paint(points: np.ndarray, tris: np.ndarray, groups: dict[str, np.ndarray], eyes: dict[str, dict]) -> np.ndarray:
    """Per-vertex colours that read as a face: skin with soft lips and brows, a dark mouth, eyes with irises."""
    n = len(points)
    c = np.zeros((n, 3))
    c[:] = COLORS["skin"]
    lip = np.zeros(n)
    lip[np.union1d(groups["upper_lip"], groups["lower_lip"])] = 1.0
    brow = np.zeros(n)
    brow[np.union1d(groups["brow_l"], groups["brow_r"])] = 0.6
    skin_tris = tris[np.isin(tris, groups["skin"]).all(axis=1)]
    lip, brow = _smooth(np.c_[lip, brow], skin_tris, 3).T
    c += lip[:, None] * (np.array(COLORS["lips"]) - COLORS["skin"])
    c += brow[:, None] * (np.array(COLORS["brow"]) - COLORS["skin"])
    c[_range("mouth_socket")] = COLORS["socket"]
    c[_range("eye_sockets")] = COLORS["eye_socket"]
    c[_range("gums_tongue")] = COLORS["gums"]
    c[groups["tongue"]] = COLORS["tongue"]
    c[_range("teeth")] = COLORS["teeth"]
    _darken_inside_mouth(points, c)
    # lashes: dark at the root, fading towards the skin's colour at the tip (the kit's cards are alpha-textured;
    # drawn opaque, a uniform colour would read as a band)
    lashes = _range("lashes")
    d = cKDTree(points[_range("face")]).query(points[lashes])[0]
    t = np.clip(d / 3.0, 0.0, 1.0)[:, None] * 0.8
    c[lashes] = (1 - t) * np.array(COLORS["lashes"]) + t * np.array(COLORS["skin"])
    for e in eyes.values():
        ids, r, ahead = e["eyeball"], e["radial"], e["ahead"]
        t_iris = np.clip((IRIS_RADIUS - r) / 0.6, 0, 1) * ahead  # a soft limbus
        t_pupil = np.clip((PUPIL_RADIUS - r) / 0.4, 0, 1) * ahead
        col = np.array(COLORS["sclera"]) * (1 - t_iris[:, None]) + np.array(COLORS["iris"]) * t_iris[:, None]
        col = col * (1 - t_pupil[:, None]) + np.array(COLORS["pupil"]) * t_pupil[:, None]
        c[ids] = col
    c[_range("eye_shells")] = COLORS["sclera"]
    return np.clip(np.rint(c), 0, 255).astype(np.uint8)


MOUTH_SHADOW_MM = 45.0  # depth behind the front teeth over which the mouth's inside fades into its shadow


def _darken_inside_mouth(points: np.ndarray, c: np.ndarray) -> None:
    """Fade the gums, tongue and teeth towards the socket's dark colour with depth behind the front teeth.

    Why: the viewport and the renderer light each vertex by a headlight alone, so the back of an open mouth
    (facing the viewer) is lit as brightly as the lips and reads as a flat pink wall; in a real mouth little
    light gets past the lips. Depth stands in for that occlusion (baked into the colours, no cost per frame).
    """
    teeth = _range("teeth")
    front = points[teeth, 2].max()
    for ids, keep in ((_range("gums_tongue"), 0.15), (teeth, 0.45)):
        t = np.clip((front - points[ids, 2]) / MOUTH_SHADOW_MM, 0.0, 1.0)
        f = keep + (1.0 - keep) * (1.0 - t * t * (3.0 - 2.0 * t))  # smoothstep: 1 at the front, `keep` deep
        c[ids] = COLORS["socket"] + (c[ids] - COLORS["socket"]) * f[:, None]


def _cache_key() -> str:
    """Changes with this converter and the point table, so a cached face is remade after either changes."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in ("ict.py", "ict_points.py", "importer.py"):
        h.update((here / f).read_bytes())
    return h.hexdigest()[:10]


def cached_face_path(folder: Path) -> Path:
    return folder / f"{NAME}-{_cache_key()}.face.npz"


def named_face(name: "str | os.PathLike[str] | None") -> FaceMesh | None:
    """The face a downloadable kit's name stands for (``--face ict-facekit``), or None for any other name."""
    return load_ict_face() if name is not None and str(name) == NAME else None


def load_ict_face() -> FaceMesh:
    """The converted head, from the cache or made from the kit's files (which must be here: `fba face get`)."""
    from muscles.faces.fetch import ICT, FetchError, cache_dir, data_dir, local_files  # noqa: PLC0415

    paths = local_files(ICT, (OBJ,))
    if paths is None:
        raise FetchError(f"{NAME}: the kit's files are not in {data_dir(ICT)}; get them with: fba face get {NAME}")
    out = cached_face_path(cache_dir(ICT))
    if out.is_file():
        return load_face(out)
    face = convert(paths[OBJ])
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        for old in out.parent.glob(f"{NAME}-*.face.npz"):
            old.unlink()
        save_face(face, out)
    except OSError:
        pass  # a read-only cache: the face is simply made again next time
    return face
