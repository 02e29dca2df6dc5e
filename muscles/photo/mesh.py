"""The triangulated 2-D wireframe over a photo face.

Vertices: the feature points, a densely sampled lip-contact line (the *seam*), the jaw line and the
hairline, a fine lattice over the face, a coarse one over the rest of the picture, and anchors along
the image border. A Delaunay triangulation joins them.

Why the seam is special: a closed-mouth photo has no inside, so the mouth can only open if the upper
and lower lips are separate rims. The seam is sampled more finely than any other vertex lies near it,
which makes each of its segments a Gabriel edge (the circle on it as diameter is empty), so Delaunay
keeps every segment; the seam's inner vertices are then doubled, the triangles below the seam taking
the lower copy. Between the two rims the renderer shows a dark mouth interior.

Coordinates are image pixels (x right, y down) throughout, like the feature points: pixel (i, j) has its
centre at x = i, y = j, so the picture spans -0.5 .. w - 0.5.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import Delaunay, cKDTree

from muscles.model import fit_ellipse
from muscles.photo.face import PhotoFace, PhotoFaceError
from muscles.photo.plane import inside_polygon

#: The lip-contact line, from the face's right corner (image left) to its left corner (image right),
#: along the lower inner lip (which is where the lips meet in the neutral face).
SEAM_POINTS = ("2.5", "2.9", "2.3", "2.8", "2.4")
#: Feature points of the lower lip: on the seam they take its lower rim (all others the upper one).
LOWER_LIP_POINTS = frozenset({"2.3", "2.8", "2.9", "8.2", "8.7", "8.8"})
JAW_LINE = ("2.14", "2.12", "2.1", "2.11", "2.13")
HAIRLINE = ("11.2", "11.1", "11.3")
EYES = {"left": ("3.11", "3.1", "3.7", "3.3"), "right": ("3.12", "3.2", "3.8", "3.4")}
#: Each eye's corners and lid centres (upper, lower): the lid margins along which the lids split off the eye.
#: The corner ids 3.7/3.8/3.11/3.12 follow the FDP wording recalled in the spec (UNVERIFIED, marked M there).
LIDS = {"left": ("3.11", "3.7", "3.1", "3.3"), "right": ("3.8", "3.12", "3.2", "3.4")}
#: The part of a lid margin near the corners stays joined (the lids barely move there).
LID_SPLIT_FROM, LID_SPLIT_TO = 0.04, 0.96


#: Depth of the mouth interior behind the picture (pixels): hidden while the lips touch.
CAVITY_DEPTH = -0.5
#: Depth of the eyes: the lids (at 0) slide over them when they close.
EYEBALL_DEPTH = -0.25


def to_model(xy: np.ndarray) -> np.ndarray:
    """Image pixels (x right, y down) -> the standard's axes in the plane z = 0 (x = face's left, y up)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([xy[:, 0], -xy[:, 1], np.zeros(len(xy))])


def to_image(xyz: np.ndarray) -> np.ndarray:
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    return np.column_stack([xyz[:, 0], -xyz[:, 1]])


@dataclass
class PhotoMesh:
    """The wireframe: neutral points (N,2) px, triangles (M,3) counter-clockwise on screen, and its parts."""

    points: np.ndarray
    triangles: np.ndarray
    feature_points: dict[str, int]  # fp id -> vertex id
    seam_upper: np.ndarray  # vertex ids along the seam, corner to corner (upper rim)
    seam_lower: np.ndarray  # the same positions' lower-rim copies (the corners are shared)
    seam_normal: np.ndarray  # (S,2) unit normals pointing down (into the lower lip)
    border: np.ndarray  # vertex ids on the image border
    lowerness: np.ndarray  # (N,) 0 = upper lip side, 1 = lower lip/jaw side, smooth beside the mouth
    eye_ellipses: dict[str, tuple[np.ndarray, float, float, float]]  # side -> (centre, a, b, angle)
    size: tuple[int, int]  # image (width, height)
    #: lid margins split like the lips: (lid vertex ids, eyeball-side copies, unit normals towards the eye)
    lid_lines: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    eyeballs: dict[str, np.ndarray] = field(default_factory=dict)  # "left"/"right" -> vertex ids of the eye

    @property
    def n_points(self) -> int:
        return len(self.points)


def signed_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Twice the signed area of each triangle, positive when counter-clockwise in the x-right, y-up view."""
    a, b, c = (points[triangles[:, i]] for i in range(3))
    # image y points down: flip it so that "counter-clockwise on screen" is positive
    return -((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))


def _curve(points: list[np.ndarray], spacing: float) -> np.ndarray:
    """A smooth curve through the points (chord-length cubic spline), resampled at about ``spacing``."""
    p = np.asarray(points, dtype=np.float64)
    chord = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
    keep = np.r_[True, np.diff(chord) > 1e-9]
    p, chord = p[keep], chord[keep]
    if len(p) < 2:
        return p
    n = max(2, int(np.ceil(chord[-1] / spacing)) + 1)
    t = np.linspace(0.0, chord[-1], n)
    if len(p) == 2:
        return p[0] + (p[1] - p[0]) * (t / chord[-1])[:, None]
    spline = CubicSpline(chord, p, bc_type="natural")
    return spline(t)


def _lattice(x0: float, y0: float, x1: float, y1: float, h: float) -> np.ndarray:
    """A triangular lattice of spacing h over a box (every other row shifted by h/2)."""
    ys = np.arange(y0, y1 + 1e-9, h * np.sqrt(3) / 2)
    rows = []
    for i, y in enumerate(ys):
        xs = np.arange(x0 + (h / 2 if i % 2 else 0.0), x1 + 1e-9, h)
        rows.append(np.column_stack([xs, np.full(len(xs), y)]))
    return np.vstack(rows) if rows else np.zeros((0, 2))


def _far_from(candidates: np.ndarray, existing: np.ndarray, dmin: float) -> np.ndarray:
    if len(existing) == 0 or len(candidates) == 0:
        return candidates
    d, _ = cKDTree(existing).query(candidates)
    return candidates[d >= dmin]


def build_mesh(face: PhotoFace, detail: float = 1.0) -> PhotoMesh:
    """Triangulate the photo face. ``detail`` scales the lattice density (1 = about ES0/10 in the face)."""
    w, h = face.image().shape[1], face.image().shape[0]
    pts = {k: np.asarray(v, dtype=np.float64) for k, v in face.points.items()}
    for k, (x, y) in face.points.items():
        if not (0 < x < w - 1 and 0 < y < h - 1):
            raise PhotoFaceError(f"{face.source or 'photo face'}: points.{k}: ({x:g}, {y:g}) is not inside the image")
    es0 = face.fapu().ES * 1024.0
    mw0 = face.fapu().MW * 1024.0
    fine = max(1.5, es0 / 10.0 / detail)
    coarse = max(es0 / 2.5, max(w, h) / 40.0) / detail  # the background needs few triangles

    # the seam: corner to corner along the lower inner lip, finely sampled
    seam_src = [pts[k] for k in SEAM_POINTS if k in pts]
    seam_step = max(0.75, min(fine / 2.0, mw0 / 40.0))
    seam = _curve(seam_src, seam_step)
    if len(seam) < 3:
        raise PhotoFaceError(f"{face.source or 'photo face'}: points: the mouth corners 2.4 and 2.5 coincide")
    keepout = 0.8 * float(np.max(np.linalg.norm(np.diff(seam, axis=0), axis=1)))

    # structure lines (jaw, hairline) and the feature points themselves
    fixed: list[np.ndarray] = [seam]
    jaw = [pts[k] for k in JAW_LINE if k in pts]
    if len(jaw) >= 3:
        fixed.append(_curve(jaw, fine * 1.5))
    hair = [pts[k] for k in HAIRLINE if k in pts]
    if len(hair) >= 3:
        fixed.append(_curve(hair, fine * 1.5))
    seam_tree = cKDTree(seam)

    # lid margins (upper and lower of each eye), sampled finely like the seam, without their corner ends
    margins: list[tuple[str, str, np.ndarray]] = []  # (eye, "upper"/"lower", points)
    outlines: dict[str, np.ndarray] = {}
    for eye, (c1, c2, up, lo) in LIDS.items():
        if not all(k in pts for k in (c1, c2, up, lo)):
            continue
        width = float(np.linalg.norm(pts[c1] - pts[c2]))
        step = max(0.5, min(fine / 2.0, width / 16.0))
        full = {}
        for which, mid in (("upper", up), ("lower", lo)):
            curve = _curve([pts[c1], pts[mid], pts[c2]], step)
            full[which] = curve
            t = np.linspace(0.0, 1.0, len(curve))
            part = curve[(t >= LID_SPLIT_FROM) & (t <= LID_SPLIT_TO)]
            if len(part) >= 3:
                margins.append((eye, which, part))
        outlines[eye] = np.vstack([full["upper"], full["lower"][::-1]])
    margin_pts = np.vstack([m[2] for m in margins]) if margins else np.zeros((0, 2))
    m_keep = 0.8 * max((float(np.max(np.linalg.norm(np.diff(m[2], axis=0), axis=1))) for m in margins), default=0.0)
    margin_tree = cKDTree(margin_pts) if len(margin_pts) else None

    def clear_of_margins(q: np.ndarray) -> np.ndarray:
        if margin_tree is None or len(q) == 0:
            return np.ones(len(q), dtype=bool)
        return margin_tree.query(q)[0] >= m_keep

    fp_ids = []
    fp_xy = []
    for k, p in pts.items():
        if k in SEAM_POINTS:
            continue
        if seam_tree.query(p)[0] < keepout:
            continue  # on the seam (a closed mouth's upper inner lip): mapped to the seam below
        if not clear_of_margins(p[None])[0]:
            continue  # on a lid margin: mapped to it below
        fp_ids.append(k)
        fp_xy.append(p)
    fp_xy = np.asarray(fp_xy).reshape(-1, 2)

    # the jaw line and hairline keep clear of the seam (so that its segments stay Delaunay edges) and
    # of the feature points (whose exact positions matter more)
    extra = np.vstack(fixed[1:]) if len(fixed) > 1 else np.zeros((0, 2))
    if len(extra):
        extra = extra[
            (seam_tree.query(extra)[0] >= keepout) & _far_from_mask(extra, fp_xy, 0.3 * fine) & clear_of_margins(extra)
        ]

    all_fp = np.array([p for p in pts.values()])
    lo, hi = all_fp.min(axis=0) - 0.7 * es0, all_fp.max(axis=0) + 0.7 * es0
    lo = np.maximum(lo, 0.0)
    hi = np.minimum(hi, [w - 1.0, h - 1.0])
    fine_grid = _lattice(lo[0], lo[1], hi[0], hi[1], fine)
    coarse_grid = _lattice(0.0, 0.0, w - 1.0, h - 1.0, coarse)
    inside_box = np.all((coarse_grid > lo - fine) & (coarse_grid < hi + fine), axis=1)
    coarse_grid = coarse_grid[~inside_box]

    n_side = max(4, int(np.ceil(max(w, h) / coarse)))
    # the border runs along the outer edges of the edge pixels (pixel i spans i - 0.5 .. i + 0.5)
    bx = np.linspace(-0.5, w - 0.5, n_side + 1)
    by = np.linspace(-0.5, h - 0.5, n_side + 1)
    border_pts = np.unique(
        np.vstack(
            [
                np.column_stack([bx, np.full_like(bx, -0.5)]),
                np.column_stack([bx, np.full_like(bx, h - 0.5)]),
                np.column_stack([np.full_like(by, -0.5), by]),
                np.column_stack([np.full_like(by, w - 0.5), by]),
            ]
        ),
        axis=0,
    )

    structure = np.vstack([seam, margin_pts, fp_xy, extra])
    grid = np.vstack([fine_grid, coarse_grid])
    grid = grid[np.all((grid > 0.5 * fine) & (grid < np.array([w - 1.0, h - 1.0]) - 0.5 * fine), axis=1)]
    grid = _far_from(grid, structure, 0.6 * fine)
    grid = grid[seam_tree.query(grid)[0] >= keepout] if len(grid) else grid
    grid = grid[clear_of_margins(grid)] if len(grid) else grid
    grid = _far_from(grid, border_pts, 0.5 * coarse)

    # order: seam, lid margins, feature points, jaw and hairline, lattice, border
    n_seam = len(seam)
    n_marg = len(margin_pts)
    verts = np.vstack([seam, margin_pts, fp_xy, extra, grid, border_pts])
    tri = Delaunay(verts).simplices.astype(np.int64)

    # every seam segment must be an edge of the triangulation (see the module docstring)
    edges = {tuple(sorted(e)) for t in tri for e in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}
    broken = [i for i in range(n_seam - 1) if (i, i + 1) not in edges]
    if broken:
        raise PhotoFaceError(f"{face.source or 'photo face'}: the lip line could not be kept in the wireframe")

    # seam normals (pointing down in the image, into the lower lip)
    tangent = np.gradient(seam, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    normal *= np.where(normal[:, 1] < 0, -1.0, 1.0)[:, None]

    # double the inner seam vertices; triangles below the seam take the lower copy
    n = len(verts)
    inner = np.arange(1, n_seam - 1)
    lower_of = {int(i): n + j for j, i in enumerate(inner)}
    verts = np.vstack([verts, seam[inner]])
    on_seam = np.zeros(len(verts), dtype=bool)
    on_seam[:n_seam] = True
    for t_idx, t in enumerate(tri):
        seam_here = [v for v in t if 0 < v < n_seam - 1]
        if not seam_here:
            continue
        off = [v for v in t if not on_seam[v]]
        ref = int(seam_here[0])
        probe = verts[off].mean(axis=0) if off else verts[t].mean(axis=0)
        if float(np.dot(probe - seam[ref], normal[ref])) > 0:
            tri[t_idx] = [lower_of.get(int(v), v) if 0 < v < n_seam - 1 else v for v in t]

    # counter-clockwise on screen
    areas = signed_areas(verts, tri)
    tri[areas < 0] = tri[areas < 0][:, [0, 2, 1]]

    seam_upper = np.arange(n_seam)
    seam_lower = np.r_[0, [lower_of[int(i)] for i in inner], n_seam - 1]

    lid_lines, eyeballs = _split_lids(verts, tri, margins, outlines, n_seam, edges)
    verts = np.vstack([verts, *[verts[lid[1:-1]] for lid, _, _ in lid_lines]]) if lid_lines else verts
    areas = signed_areas(verts, tri)
    tri[areas < 0] = tri[areas < 0][:, [0, 2, 1]]

    fp_map: dict[str, int] = {k: n_seam + n_marg + i for i, k in enumerate(fp_ids)}
    if n_marg:
        for k in pts:  # points on a lid margin: its lid side
            if k not in fp_map and k not in SEAM_POINTS and not clear_of_margins(pts[k][None])[0]:
                fp_map[k] = n_seam + int(margin_tree.query(pts[k])[1])
    for k in SEAM_POINTS:
        if k in pts:
            j = int(seam_tree.query(pts[k])[1])
            fp_map[k] = int(seam_lower[j])
    for k in pts:  # points that sit on the seam (a closed mouth's inner lip, corners close to it)
        if k not in fp_map:
            j = int(seam_tree.query(pts[k])[1])
            fp_map[k] = int(seam_lower[j] if k in LOWER_LIP_POINTS else seam_upper[j])

    border = np.arange(n - len(border_pts), n)
    lowerness = _lowerness(verts, seam, normal, seam_upper, seam_lower)
    eyes = {}
    for side, ids in EYES.items():
        if all(k in pts for k in ids):
            try:
                eyes[side] = fit_ellipse(np.array([pts[k] for k in ids]))
            except ValueError:
                pass
    lowerness = np.r_[lowerness, np.zeros(len(verts) - len(lowerness))]  # the eyes' copies: upper side
    return PhotoMesh(verts, tri, fp_map, seam_upper, seam_lower, normal, border, lowerness, eyes, (w, h),
                     lid_lines, eyeballs)  # fmt: skip


def _split_lids(verts, tri, margins, outlines, n_seam, edges):
    """Double each lid margin's inner vertices; the triangles on the eye's side take the copies (in place).

    Returns the lid lines (lid ids, eye-side copy ids, unit normals towards the eye) and each eye's vertices
    (inside its outline, plus the copies). The copies are numbered after ``verts`` in the order returned.
    An eye whose margin did not survive the triangulation keeps its lids joined to it (nothing split).
    """

    lines, eyeballs = [], {}
    start = n_seam
    n_next = len(verts)
    for eye, _which, part in margins:
        ids = np.arange(start, start + len(part))
        start += len(part)
        if any(tuple(sorted((int(a), int(b)))) not in edges for a, b in zip(ids[:-1], ids[1:])):
            continue
        centre = outlines[eye].mean(axis=0)
        tangent = np.gradient(part, axis=0)
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
        normal *= np.where(np.einsum("ij,ij->i", centre - part, normal) < 0, -1.0, 1.0)[:, None]
        inner = ids[1:-1]
        copy_of = {int(v): n_next + j for j, v in enumerate(inner)}
        n_next += len(inner)
        pos = {int(v): k for k, v in enumerate(ids)}
        for t_idx, t in enumerate(tri):
            here = [int(v) for v in t if int(v) in copy_of]
            if not here:
                continue
            off = [int(v) for v in t if int(v) not in pos]
            probe = verts[off].mean(axis=0) if off and max(off) < len(verts) else centre
            ref = pos[here[0]]
            if float(np.dot(probe - part[ref], normal[ref])) > 0:
                tri[t_idx] = [copy_of.get(int(v), int(v)) for v in t]
        copies = np.r_[ids[0], [copy_of[int(v)] for v in inner], ids[-1]]
        lines.append((ids, copies, normal))
        eyeballs.setdefault(eye, []).extend(copy_of.values())
    for eye, outline in outlines.items():
        if eye in eyeballs:
            lid_ids = {int(v) for lid, _, _ in lines for v in lid}
            inside = np.nonzero(inside_polygon(verts, outline))[0]
            eyeballs[eye] = np.array(sorted(set(eyeballs[eye]) | {int(v) for v in inside} - lid_ids), dtype=np.int64)
    return lines, eyeballs


def _far_from_mask(candidates: np.ndarray, existing: np.ndarray, dmin: float) -> np.ndarray:
    if len(existing) == 0:
        return np.ones(len(candidates), dtype=bool)
    d, _ = cKDTree(existing).query(candidates)
    return d >= dmin


def _lowerness(
    verts: np.ndarray, seam: np.ndarray, normal: np.ndarray, seam_upper: np.ndarray, seam_lower: np.ndarray
) -> np.ndarray:
    """0 on the upper-lip side of the mouth, 1 on the lower-lip (jaw) side.

    Between the corners the seam splits the two sides sharply (no triangle straddles it); beyond the
    corners the change is spread over a band that widens with the distance from the corner, so that the
    cheeks beside the mouth stretch smoothly instead of tearing.
    """
    corner_r, corner_l = seam[0], seam[-1]
    axis = corner_l - corner_r
    half = np.linalg.norm(axis) / 2.0
    axis /= 2.0 * half
    centre = (corner_l + corner_r) / 2.0
    rel = verts - centre
    u = rel @ axis
    j = cKDTree(seam).query(verts)[1]
    off = np.einsum("ij,ij->i", verts - seam[j], normal[j])
    beyond = np.maximum(np.abs(u) - half, 0.0)
    band = np.maximum(beyond * 1.2, 1e-6)
    t = np.clip(off / band, -1.0, 1.0)
    s = 0.5 + 0.5 * np.sin(t * np.pi / 2)
    s[(beyond == 0) & (off > 0)] = 1.0
    s[(beyond == 0) & (off <= 0)] = 0.0
    s[seam_upper] = 0.0
    s[seam_lower] = 1.0
    s[[seam_upper[0], seam_upper[-1]]] = 0.5
    return s
