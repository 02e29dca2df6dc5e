"""Import a user's head mesh as a FaceMesh: geometry from any file pyvista reads (or CANDIDE-3 .wfm),
feature points from a feature-point file, and everything else carried over from the default face.

Why carry over from the default face: a user mesh has no vertex groups, pivots or colours, and usually only
a few marked feature points. Warping the default face onto the marked points (the same thin-plate RBF as
FDP calibration) lays its vertex groups, pivots, colours and unmarked feature points over the user mesh;
each user vertex then takes the groups of the nearest warped default vertex. Separate parts (eyeballs with
iris and pupil, teeth, tongue) go only to pieces of the user mesh that are separate too and lie mostly where
the default face has such a part, so a mesh without eyeballs does not get its eyelids called eyeballs; the
mouth interior only to vertices right next to the default one.

Vertex ids in a feature-point file are the file's own: OBJ is read here (vertex i is the i-th ``v`` line,
whatever the texture coordinates), PLY and VTK by pyvista in file order. STL has no shared vertices (the
reader merges coincident corners), so give coordinates for STL.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from codec.fapu import FAPU_POINTS, Fapu, FapuError
from codec.fdp import sort_key
from muscles.faces.featurefile import FeaturePoints
from muscles.faces.mesh import FaceMesh, load_face
from muscles.faces.meshes import MeshImportError, RawMesh, component_labels, nudged, path_length, read_mesh, unit_vector
from muscles.faces.warp import RbfWarp

#: Groups that are separate pieces of the default face (own connected components): given only to whole
#: pieces of a user mesh that lie mostly where these parts are.
PART_GROUPS: tuple[str, ...] = (
    "eyeball_l", "eyeball_r", "iris_l", "iris_r", "pupil_l", "pupil_r", "teeth_upper", "teeth_lower", "tongue",
)  # fmt: skip
#: Groups inside the head but joined to the skin: given only to user vertices right next to them.
NEAR_GROUPS: tuple[str, ...] = ("mouth_interior",)
INNER_GROUPS: tuple[str, ...] = PART_GROUPS + NEAR_GROUPS


@dataclass
class ImportReport:
    snapped: dict[str, tuple[int, float]] = field(default_factory=dict)  # fp -> (vertex, distance)
    given_vertices: list[str] = field(default_factory=list)
    estimated: dict[str, tuple[int | None, float]] = field(default_factory=dict)  # fp -> (vertex or None, dist)
    lips: str = ""
    notes: list[str] = field(default_factory=list)

    def lines(self) -> list[str]:
        out = []
        if self.given_vertices:
            out.append(f"{len(self.given_vertices)} feature points given as vertex ids")
        if self.snapped:
            far = sorted(self.snapped.items(), key=lambda kv: -kv[1][1])
            out.append(f"{len(far)} feature points snapped to their nearest vertex; farthest: "
                       + ", ".join(f"{fp} to vertex {v}, {d:.3f} away" for fp, (v, d) in far[:5]))
        if self.estimated:
            virt = [k for k, (v, _) in self.estimated.items() if v is None]
            out.append(
                f"{len(self.estimated)} feature points estimated from the default face"
                + (f" ({len(virt)} with no nearby vertex, kept as virtual points: {', '.join(virt)})" if virt else "")
            )
        if self.lips:
            out.append(self.lips)
        out.extend(self.notes)
        return out


def _resolve_points(
    mesh: RawMesh, features: FeaturePoints | None, max_snap: float, report: ImportReport,
    virtual_ids: "set[str] | frozenset[str]" = frozenset(),
) -> tuple[dict[str, int], dict[str, np.ndarray]]:
    """Feature point -> user vertex: vertex ids checked, coordinates snapped (distance reported, limit enforced).

    Points that have no geometry by nature (the template keeps them virtual: 7.1, the top of the spine)
    stay at their coordinates instead of being snapped.
    """
    out = dict(mesh.feature_points)
    virtual: dict[str, np.ndarray] = {}
    if features is None:
        return out, virtual
    n = len(mesh.points)
    for fp, v in features.vertices.items():
        if not 0 <= v < n:
            raise MeshImportError(f"{features.where(fp)}: feature point {fp} names vertex {v}, but {mesh.path} "
                               f"has vertices 0..{n - 1}")
        out[fp] = v
        report.given_vertices.append(fp)
    if features.coords:
        tree = cKDTree(mesh.points)
        for fp, xyz in features.coords.items():
            if fp in virtual_ids:
                virtual[fp] = np.asarray(xyz, dtype=float)
                continue
            d, v = tree.query(xyz)
            if d > max_snap:
                raise MeshImportError(
                    f"{features.where(fp)}: feature point {fp} at {np.round(xyz, 3).tolist()} is {d:.3f} from the "
                    f"nearest vertex of {mesh.path} (vertex {v}); the limit is {max_snap:.3f} (--max-snap)"
                )
            out[fp] = int(v)
            report.snapped[fp] = (int(v), float(d))
    return out, virtual


def _check_fapu(mesh: RawMesh, given: dict[str, int]) -> None:
    pos = {k: mesh.points[v] for k, v in given.items()}
    need = sorted({p for a, b, _ in FAPU_POINTS.values() for p in (a, b)}, key=sort_key)
    try:
        Fapu.from_feature_points(pos)
    except FapuError as e:
        hint = (f"the FAPU need feature points {', '.join(need)}" if str(e).startswith("missing") else
                "is the mesh in the standard's axes: +x to the face's own left, +y up, facing +z?")
        raise MeshImportError(f"{mesh.path}: {e} ({hint})") from None


def import_face(
    mesh: "RawMesh | str | os.PathLike[str]",
    features: FeaturePoints | None = None,
    *,
    template: FaceMesh | None = None,
    max_snap: float | None = None,
    name: str | None = None,
) -> tuple[FaceMesh, ImportReport]:
    """A FaceMesh for a user mesh. ``max_snap`` defaults to 2% of the mesh's bounding-box diagonal."""
    raw = mesh if isinstance(mesh, RawMesh) else read_mesh(mesh)
    tpl = template if template is not None else load_face()
    report = ImportReport()
    diag = float(np.linalg.norm(raw.points.max(0) - raw.points.min(0)))
    limit = 0.02 * diag if max_snap is None else float(max_snap)
    given, given_virtual = _resolve_points(raw, features, limit, report,
                                           {k for k in tpl.virtual_points if k not in tpl.feature_points})
    if not given:
        raise MeshImportError(
            f"{raw.path}: no feature points (give a feature-point file naming vertex ids or coordinates)"
        )
    _check_fapu(raw, given)

    # the default face laid over the user mesh, driven by the points both have
    marked = {**{k: raw.points[v] for k, v in given.items()}, **given_virtual}
    common = [k for k in sorted(marked, key=sort_key) if k in tpl.feature_points or k in tpl.virtual_points]
    warp = RbfWarp(np.array([tpl.fp_position(k) for k in common]), np.array([marked[k] for k in common]), common)
    laid = warp(tpl.points)
    tree_user = cKDTree(raw.points)
    es0 = Fapu.from_feature_points({k: raw.points[v] for k, v in given.items()}).ES * 1024
    near = 0.03 * es0  # "right next to": 3% of the eye separation (about 2 mm on an adult head)

    # the mesh may have co-located vertices (two lip rims on one line): a coordinate can name either, and
    # nearest-point lookups cannot tell them apart. Nudging each vertex a little towards its neighbours
    # separates them (an upper-rim vertex moves up, a lower-rim one down), on both meshes alike.
    user_nudged = nudged(raw.points, raw.triangles)
    laid_nudged = nudged(laid, tpl.triangles)
    snapped_by_coords = [fp for fp in report.snapped if fp in tpl.feature_points]

    def side_choice(fp: str, slack: float) -> int:
        """Among the vertices within ``slack`` of the nearest, the one whose neighbours lie on the side the
        default face's vertex has its neighbours (the direction of the nudge), then the nearest."""
        v, d = report.snapped[fp]
        cands = tree_user.query_ball_point(features.coords[fp], d + slack)
        if len(cands) < 2:
            return v
        t = tpl.feature_points[fp]
        want = unit_vector(laid_nudged[t] - laid[t])

        def score(c: int) -> tuple[float, float]:
            side = float(unit_vector(user_nudged[c] - raw.points[c]) @ want)
            return -round(side, 6), float(np.linalg.norm(raw.points[c] - features.coords[fp]))

        return int(min(cands, key=score))

    def take(fp: str, v: int, why: str) -> None:
        if v != given[fp]:
            given[fp] = v
            report.snapped[fp] = (v, float(np.linalg.norm(raw.points[v] - features.coords[fp])))
            report.notes.append(f"feature point {fp}: took vertex {v}, {why}")

    for fp in snapped_by_coords:  # several vertices at exactly one place
        take(fp, side_choice(fp, 1e-9 * max(diag, 1.0)), "of the vertices at that place, the one on the side the "
             "default face has it")
    # The inner lip points meet in the neutral face (2.2 on the upper rim, 2.3 on the lower one, one place).
    # If both landed on one vertex but the mesh has a rim of each lip close by, open along the mouth line,
    # each goes to its own rim.
    mw0 = float(raw.points[given["8.3"], 0] - raw.points[given["8.4"], 0]) if {"8.3", "8.4"} <= set(given) else 0.0
    for a, b in LIP_PAIRS:
        if a in snapped_by_coords and b in snapped_by_coords and given[a] == given[b] and mw0 > 0:
            va, vb = side_choice(a, 0.03 * es0), side_choice(b, 0.03 * es0)
            if va != vb and path_length(raw.points, raw.triangles, va, vb, limit=mw0) > 0.5 * mw0:
                take(a, va, f"on its own lip's rim ({b} is on the other)")
                take(b, vb, f"on its own lip's rim ({a} is on the other)")

    # feature points the user did not mark: the laid-over default ones, snapped when a vertex is near
    fps = dict(given)
    tree_nudged = cKDTree(user_nudged)
    virtual: dict[str, np.ndarray] = dict(given_virtual)
    for k in sorted(set(tpl.feature_points) | set(tpl.virtual_points), key=sort_key):
        if k in fps or k in virtual:
            continue
        if k in tpl.feature_points:
            xyz = laid[tpl.feature_points[k]]
            v = int(tree_nudged.query(laid_nudged[tpl.feature_points[k]])[1])
            d = float(np.linalg.norm(raw.points[v] - xyz))
        else:
            xyz = warp(tpl.fp_position(k))[0]
            d, v = tree_user.query(xyz)
        if k in tpl.feature_points and d <= limit:
            fps[k] = int(v)
            report.estimated[k] = (int(v), float(d))
        else:
            virtual[k] = xyz
            report.estimated[k] = (None, float(d))

    # groups: each user vertex takes the groups of the nearest laid-over default vertex
    nn = cKDTree(laid_nudged).query(user_nudged)[1]
    d_nn = np.linalg.norm(laid[nn] - raw.points, axis=1)
    member = np.zeros((tpl.n_vertices, len(tpl.groups)), dtype=bool)
    names = list(tpl.groups)
    for j, g in enumerate(names):
        member[tpl.groups[g], j] = True
    user_member = member[nn]
    for j, g in enumerate(names):
        if g in NEAR_GROUPS:
            user_member[:, j] &= d_nn <= near
    _assign_parts(raw, tpl, laid_nudged, user_nudged, names, member, user_member)
    _feature_point_groups(fps, tpl, member, user_member, report)
    groups = {g: np.flatnonzero(user_member[:, j]).astype(np.int64) for j, g in enumerate(names)}
    inner_absent = [g for g in INNER_GROUPS if g in tpl.groups and len(tpl.groups[g]) and not len(groups[g])]
    if inner_absent:
        report.notes.append("no geometry for " + ", ".join(inner_absent)
                            + ": the FAPs that move those parts move nothing on this mesh")
    report.lips = _lip_report(raw, groups, fps)

    colors = raw.colors if raw.colors is not None else tpl.colors[nn]
    face = FaceMesh(
        points=raw.points.copy(),
        triangles=raw.triangles.copy(),
        colors=np.asarray(colors, dtype=np.uint8),
        groups=groups,
        feature_points=fps,
        virtual_points=virtual,
        missing={k: v for k, v in tpl.missing.items() if k not in fps and k not in virtual},
        name=name or Path(raw.path).stem,
        pivots={k: warp(v)[0] for k, v in tpl.pivots.items()},
    )
    face.validate(raw.path)
    return face, report


def _assign_parts(raw: RawMesh, tpl: FaceMesh, laid_nudged: np.ndarray, user_nudged: np.ndarray, names: list[str],
                  member: np.ndarray, user_member: np.ndarray) -> None:
    """Separate parts by whole pieces: a piece of the user mesh lying mostly (over half its vertices) where the
    default face has a part becomes that part (each vertex: the part vertex nearest to it, and no skin group);
    every other piece loses any part label (an eyelid over a missing eyeball stays an eyelid)."""
    part_cols = [j for j, g in enumerate(names) if g in PART_GROUPS]
    if not part_cols:
        return
    is_part_tpl = member[:, part_cols].any(axis=1)
    labels = component_labels(len(raw.points), raw.triangles)
    near_part = user_member[:, part_cols].any(axis=1)
    frac = np.bincount(labels, weights=near_part) / np.bincount(labels)
    part_piece = frac[labels] > 0.5
    user_member[:, part_cols] = False
    if part_piece.any() and is_part_tpl.any():
        tpl_ids = np.flatnonzero(is_part_tpl)
        nearest = tpl_ids[cKDTree(laid_nudged[tpl_ids]).query(user_nudged[part_piece])[1]]
        user_member[part_piece] = False
        user_member[np.ix_(np.flatnonzero(part_piece), part_cols)] = member[np.ix_(nearest, part_cols)]


#: Points of the upper inner lip and their partners on the lower one (they touch in the neutral face).
LIP_PAIRS = (("2.2", "2.3"), ("2.6", "2.8"), ("2.7", "2.9"))


def _feature_point_groups(fps: dict[str, int], tpl: FaceMesh, member: np.ndarray, user_member: np.ndarray,
                          report: ImportReport) -> None:
    """A vertex carrying feature points is in exactly the groups the default face's vertices of those points
    share (separate parts only where the piece test found them). The muscles' knowledge rules name groups
    relative to their own control points (the upper lip's muscle leaves the jaw alone); a nearest-vertex guess
    near a group border must not break them. A vertex carrying points of both lips (a mesh closed along the
    mouth line) so ends up in neither lip group, and the muscles of both lips move it."""
    by_vertex: dict[int, list[str]] = {}
    for fp, v in fps.items():
        if fp in tpl.feature_points:
            by_vertex.setdefault(v, []).append(fp)
    both_lips = 0
    part = np.isin(list(tpl.groups), PART_GROUPS)
    for v, ids in by_vertex.items():
        want = np.logical_and.reduce([member[tpl.feature_points[k]] for k in ids])
        # separate parts stay as the piece test left them (a pupil point on a mesh without eyeballs is skin)
        user_member[v] = np.where(part, want & user_member[v], want)
        if any(a in ids and b in ids for a, b in LIP_PAIRS):
            both_lips += 1
    if both_lips:
        report.notes.append(f"{both_lips} vertices carry points of both lips; they are in neither lip group")


def _lip_report(raw: RawMesh, groups: dict[str, np.ndarray], fps: dict[str, int]) -> str:
    """Say whether the mesh lets the lips part along the mouth line, or is closed there.

    The lips are apart when the shortest way over the mesh from the middle of the upper inner lip (2.2) to the
    middle of the lower one (2.3) is long (round the mouth corners or through the mouth), not a step or two.
    """
    up, lo = groups.get("upper_lip", np.empty(0, int)), groups.get("lower_lip", np.empty(0, int))
    if not len(up) or not len(lo):
        return "lips: no upper/lower lip vertices found near the mouth feature points; the lips cannot be split"
    if "2.2" not in fps or "2.3" not in fps:
        return "lips: 2.2 or 2.3 is not on the mesh, so the mouth line is unknown; the lips cannot be split"
    a, b = fps["2.2"], fps["2.3"]
    mw0 = float(raw.points[fps["8.3"], 0] - raw.points[fps["8.4"], 0]) if "8.3" in fps and "8.4" in fps else 0.0
    path = path_length(raw.points, raw.triangles, a, b, limit=mw0 or np.inf) if a != b else 0.0
    in_up = np.zeros(len(raw.points), bool)
    in_up[up] = True
    in_lo = np.zeros(len(raw.points), bool)
    in_lo[lo] = True
    bridge = int((in_up[raw.triangles].any(1) & in_lo[raw.triangles].any(1)).sum())
    counts = f"{len(up)} upper, {len(lo)} lower lip vertices"
    if path > 0.5 * mw0:
        return f"lips: split along the mouth line ({counts}; the mesh is open between 2.2 and 2.3)"
    return (f"lips: grouped by side of the mouth line ({counts}), but the mesh is closed there (2.2 to 2.3 is "
            f"{path:.2f} over the surface, {bridge} triangles join the lips): the lips cannot part, and an open "
            "mouth stretches the triangles between them")
