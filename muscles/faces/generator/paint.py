"""Colours, named vertex groups and the 84 FDP feature points of the generated default face.

Kept apart from the geometry so that what a region *means* (which vertices are the upper lip, the jaw,
the left brow; where 8.5 sits) is written in one place, next to the colours that show it.
"""

from __future__ import annotations

import numpy as np

from codec.fdp import FEATURE_POINT_IDS
from muscles.faces.generator.grid import angles_of, cast_angles
from muscles.faces.generator.layout import L
from muscles.faces.generator.parts import INTERIOR
from muscles.faces.generator.sdf import ellipsoid, nose
from muscles.faces.mesh import FaceMesh

SKIN = np.array((222, 184, 160), float)
LIP = np.array((188, 110, 106), float)
BROW = np.array((96, 68, 50), float)
NOSTRIL = np.array((110, 66, 62), float)
HAIR = np.array((70, 52, 42), float)
HAIR_EDGE = 7.0  # mm: the hairline's soft edge at the front, wider towards the back (there the columns are
#: up to 10 mm apart, and a sharper edge shows them as stairs)
#: the hairline's height (y, mm) by azimuth about the vertical axis (0 = front, pi = back): through 11.1 and
#: 11.2/11.3, above the ears, down behind them to the nape
HAIRLINE = ((0.0, 63.0), (0.6, 53.0), (1.05, 46.0), (1.35, 36.0), (1.75, 28.0), (2.05, 8.0), (2.35, -30.0),
            (2.6, -62.0), (np.pi, -70.0))  # fmt: skip
LIP_EDGE = 3.0  # mm: width of the vermilion border's colour step (the rows above the lip are ~3 mm apart)


def _smooth(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def upper_border(x: np.ndarray, stom_y: float) -> np.ndarray:
    """Upper vermilion border (with the Cupid's bow: 8.9/8.10 high points at x = +-6 mm, a dip at 8.1)."""
    xc = L.mouth_corner_x + 0.5
    base = L.vermilion_upper * np.clip(1 - (x / xc) ** 2, 0, 1) ** 0.55
    bow = 0.7 * np.exp(-(((np.abs(x) - 6.0) / 4.0) ** 2)) - 0.5 * np.exp(-((x / 3.0) ** 2))
    return stom_y + base + bow


def lower_border(x: np.ndarray, stom_y: float) -> np.ndarray:
    xc = L.mouth_corner_x + 0.5
    return stom_y - L.vermilion_lower * np.clip(1 - (x / xc) ** 2, 0, 1) ** 0.6


def hair_weight(p: np.ndarray) -> np.ndarray:
    """0 (skin) .. 1 (hair) of a short crop painted on the scalp: the head is not bald, and paint has no
    thickness (11.5 stays on 11.4)."""
    phi = np.abs(np.arctan2(p[:, 0], p[:, 2]))
    a, h = np.array(HAIRLINE).T
    slope = np.interp(phi, 0.5 * (a[1:] + a[:-1]), np.diff(h) / np.diff(a)) / 75.0  # mm of height per mm round
    across = (p[:, 1] - np.interp(phi, a, h)) / np.sqrt(1.0 + slope**2)  # the distance across the line, so the
    width = HAIR_EDGE * (1.0 + 1.8 * (phi / np.pi) ** 2)  # edge is as soft where it runs down behind the ears
    return _smooth(across / width + 0.5)


def brow_curve(side: float) -> np.ndarray:
    """(50,2) points of the brow's centre line (a quadratic Bezier through inner end, top and outer end)."""
    p0, pt, p2 = (np.array(v, float) for v in (L.brow_inner, L.brow_top, L.brow_outer))
    p1 = 2 * pt - (p0 + p2) / 2
    s = np.linspace(0, 1, 60)[:, None]
    c = (1 - s) ** 2 * p0 + 2 * s * (1 - s) * p1 + s**2 * p2
    c[:, 0] *= side
    return c


def brow_weight(p: np.ndarray, side: float) -> tuple[np.ndarray, np.ndarray]:
    """Brow hair weight (0..1) and the distance beyond the brow's edge, from the front projection."""
    c = brow_curve(side)
    d = np.linalg.norm(p[:, None, :2] - c[None], axis=2)
    k = np.argmin(d, axis=1)
    s = k / (len(c) - 1)
    hw = 3.6 * (1 - s) + 1.3 * s + 0.6 * np.sin(np.pi * s)
    dist = d[np.arange(len(p)), k] - hw
    front = (p[:, 2] > 50) & (side * p[:, 0] > 0)
    w = np.where(front, _smooth(-dist / 3.0 + 0.5), 0.0)
    return w, np.where(front, dist, np.inf)


def assemble(sb, points, triangles, skin_total, extra_color, sleeve_ids, lid_sleeves, parts) -> FaceMesh:
    g = sb.grid
    R, C = g.shape
    n_grid = sb.n_grid
    N = len(points)
    P = points
    idx = np.arange(N)
    is_grid = idx < n_grid
    n_skin_total = len(skin_total)

    # which side of the mouth slit each grid vertex lies on
    mouth = sb.slit("mouth")
    row_of = np.full(N, -1)
    row_of[: R * C] = np.repeat(np.arange(R), C)
    col_of = np.full(N, -1)
    col_of[: R * C] = np.tile(np.arange(C), R)
    dups = {}
    for s in g.slits:
        for c, v in s.dup.items():
            row_of[v], col_of[v] = s.row, c
            dups[v] = s.name
    is_dup = np.zeros(N, bool)
    is_dup[list(dups)] = True
    row_of[sb.top], row_of[sb.bottom] = R, -1
    on_mouth_row = (row_of == mouth.row) & is_grid
    inner_mouth = np.isin(col_of, list(mouth.inner_cols))
    mouth_dup = np.array([dups.get(i) == "mouth" for i in range(N)])
    upper_side = is_grid & ((row_of > mouth.row) | (on_mouth_row & inner_mouth & ~mouth_dup))
    lower_side = is_grid & (((row_of < mouth.row) & ~is_dup) | mouth_dup)
    upper_side |= np.isin(idx, sleeve_ids[True])
    lower_side |= np.isin(idx, sleeve_ids[False])
    stom = P[sb.rim("mouth", True)[len(sb.rim("mouth", True)) // 2]]
    stom_y = stom[1]

    # ---------------------------------------------------------------- colours
    col = np.tile(SKIN, (N, 1))
    x, y, z = P[:, 0], P[:, 1], P[:, 2]
    front = is_grid & (z > 70)
    xc = L.mouth_corner_x + 0.5
    ub, lb = upper_border(x, stom_y), lower_border(x, stom_y)
    # a smooth step about as wide as the rows are apart there, so the border is a gradient, not per-row steps
    inside = _smooth((ub - y) / LIP_EDGE + 0.5) * _smooth((y - lb) / LIP_EDGE + 0.5)
    w_lip = np.where(front & (np.abs(x) < xc + 1), inside, 0.0)
    col = col * (1 - w_lip[:, None]) + LIP * w_lip[:, None]
    for side in (1.0, -1.0):
        wb, _ = brow_weight(P, side)
        wb = np.where(is_grid, wb, 0.0)
        col = col * (1 - 0.9 * wb[:, None]) + BROW * 0.9 * wb[:, None]
    w_h = np.where(is_grid & (np.arange(N) < n_skin_total), hair_weight(P), 0.0)
    col = col * (1 - w_h[:, None]) + HAIR * w_h[:, None]
    m = np.abs(P.copy())
    m[:, 1:] = P[:, 1:]
    nd = ellipsoid(m, L.nostril_c, L.nostril_r)
    w_n = np.where(is_grid, _smooth(-(nd - 0.8) / 1.5), 0.0)
    col = col * (1 - w_n[:, None]) + NOSTRIL * w_n[:, None]
    for i, c in extra_color.items():
        col[i] = c
    for _key, (part, ids) in parts.items():
        col[ids] = part.colors
    # the lip contact line a touch darker, so closed lips read as two lips
    rims = sb.rim("mouth", True)[1:-1] + sb.rim("mouth", False)[1:-1]
    col[rims] *= 0.82
    # the mouth's corners as dark as the rims beside them: they are the corners of the bag's rim too, and in
    # skin colour they lit a fan into the open mouth
    up_rim = sb.rim("mouth", True)
    col[up_rim[0]], col[up_rim[-1]] = col[up_rim[1]], col[up_rim[-2]]
    colors = np.clip(np.round(col), 0, 255).astype(np.uint8)

    # ---------------------------------------------------------------- groups
    def ids_of(mask) -> np.ndarray:
        return np.flatnonzero(mask).astype(np.int64)

    part_ids = {k: v[1] for k, v in parts.items()}
    surface = np.zeros(N, bool)
    surface[:n_skin_total] = True
    dark = tuple(INTERIOR)
    dark_sleeve = np.array([tuple(extra_color.get(i, ())) == dark for i in range(N)])
    groups: dict[str, np.ndarray] = {}
    skin = surface.copy()
    skin[part_ids["ear_l"]] = True
    skin[part_ids["ear_r"]] = True
    skin &= ~dark_sleeve
    groups["skin"] = ids_of(skin)
    corners = [g.vid(mouth.row, mouth.c0), g.vid(mouth.row, mouth.c1)]
    near_mouth_u = ((x / (xc + 3)) ** 2 + ((y - stom_y) / 17.0) ** 2 <= 1) & (z > 70)
    near_mouth_l = ((x / (xc + 3)) ** 2 + ((y - stom_y) / 15.0) ** 2 <= 1) & (z > 70)
    up = upper_side & (near_mouth_u | np.isin(idx, sleeve_ids[True]))
    lo = lower_side & (near_mouth_l | np.isin(idx, sleeve_ids[False]))
    up[corners] = lo[corners] = False
    groups["upper_lip"] = ids_of(up)
    groups["lower_lip"] = ids_of(lo)
    groups["upper_lip_inner"] = np.asarray(sleeve_ids[True], dtype=np.int64)  # the sleeves inside the mouth
    groups["lower_lip_inner"] = np.asarray(sleeve_ids[False], dtype=np.int64)
    neck = surface & is_grid & (y < -109.5 - 0.618 * z)
    s_back = np.clip((70 - z) / 70, 0, 1)
    jaw = lower_side & (y < stom_y + 38 * s_back) & (z > -2) & ~neck
    jaw |= lo
    jaw[part_ids["teeth_lower"]] = True
    jaw[part_ids["tongue"]] = True
    groups["jaw"] = ids_of(jaw)
    groups["chin"] = ids_of(jaw & surface & (np.abs(x) < 24) & (y < stom_y - 16) & (z > 50))
    groups["neck"] = ids_of(neck)
    for name, side, tag in (("eye_l", 1.0, "l"), ("eye_r", -1.0, "r")):
        s = sb.slit(name)
        centre = np.array([side * L.eye_c[0], L.eye_c[1], L.eye_c[2]])
        near = surface & (np.linalg.norm(P - centre, axis=1) < L.lid_radius + 2.5)
        eye_dup = np.array([dups.get(i) == name for i in range(N)])
        ends = [g.vid(s.row, s.c0), g.vid(s.row, s.c1)]
        upper_lid = near & is_grid & ~eye_dup & (row_of >= s.row) & (y > L.eye_c[1] - 2)
        lower_lid = near & is_grid & (eye_dup | (row_of < s.row)) & (y < L.eye_c[1] + 2)
        upper_lid[ends] = lower_lid[ends] = False
        upper_lid[lid_sleeves[(name, True)]] = True
        lower_lid[lid_sleeves[(name, False)]] = True
        groups[f"eyelid_upper_{tag}"] = ids_of(upper_lid)
        groups[f"eyelid_lower_{tag}"] = ids_of(lower_lid)
        eb_part, eb_ids = parts[f"eyeball_{tag}"]
        groups[f"eyeball_{tag}"] = eb_ids.astype(np.int64)
        groups[f"iris_{tag}"] = eb_ids[eb_part.subsets["iris"]].astype(np.int64)
        groups[f"pupil_{tag}"] = eb_ids[eb_part.subsets["pupil"]].astype(np.int64)
        wb, dist = brow_weight(P, side)
        groups[f"brow_{tag}"] = ids_of(is_grid & (dist < 3.0))
    nose_d = nose(P)
    nose_mask = is_grid & (nose_d < 1.5) & (y < 10) & (y > stom_y + 20)
    groups["nose"] = ids_of(nose_mask)
    lids = np.zeros(N, bool)
    for k in ("eyelid_upper_l", "eyelid_upper_r", "eyelid_lower_l", "eyelid_lower_r"):
        lids[groups[k]] = True
    for tag, side in (("l", 1.0), ("r", -1.0)):
        cheek = (is_grid & (side * x > 0) & (((side * x - 42) / 24) ** 2 + ((y + 34) / 27) ** 2 <= 1) & (z > 30)
                 & ~nose_mask & ~up & ~lo & ~jaw & ~lids)  # fmt: skip
        groups[f"cheek_{tag}"] = ids_of(cheek)
        groups[f"ear_{tag}"] = part_ids[f"ear_{tag}"].astype(np.int64)
    groups["teeth_upper"] = part_ids["teeth_upper"].astype(np.int64)
    groups["teeth_lower"] = part_ids["teeth_lower"].astype(np.int64)
    groups["tongue"] = part_ids["tongue"].astype(np.int64)
    groups["mouth_interior"] = np.union1d(part_ids["mouth_interior"], ids_of(dark_sleeve)).astype(np.int64)
    groups["eye_socket_l"] = part_ids["eye_socket_l"].astype(np.int64)
    groups["eye_socket_r"] = part_ids["eye_socket_r"].astype(np.int64)
    forehead = is_grid & (y > L.brow_top[1] + 4) & (y < L.hairline_y + 14) & (np.abs(x) < 55) & (z > 40)
    groups["forehead"] = ids_of(forehead)
    groups = {k: np.unique(v).astype(np.int64) for k, v in groups.items()}

    # ---------------------------------------------------------------- feature points
    fp: dict[str, int] = {}
    grid_ids = np.flatnonzero(is_grid & ~is_dup)

    def snap_dir(target, among=grid_ids) -> int:
        """The vertex nearest to where the grid ray through `target` meets the skin."""
        a, e = angles_of(target)
        on_skin = cast_angles(np.array([a]), np.array([e]))[0]
        return int(among[np.argmin(np.linalg.norm(P[among] - on_skin, axis=1))])

    def snap(target, among) -> int:
        return int(among[np.argmin(np.linalg.norm(P[among] - np.asarray(target, float), axis=1))])

    c_mid = int(np.argmin(np.abs(g.az)))
    c_back = int(np.argmin(np.abs(np.abs(g.az) - np.pi)))
    midline = np.array([g.vid(r, c_mid) for r in range(R)])
    backline = np.array([g.vid(r, c_back) for r in range(R)])
    mid_front = midline[P[midline, 2] > 40]

    chin_front = mid_front[(P[mid_front, 2] > 55) & (P[mid_front, 1] > -150)]  # not the neck below it
    fp["2.1"] = int(chin_front[np.argmin(P[chin_front, 1])])
    up_rim, lo_rim = sb.rim("mouth", True), sb.rim("mouth", False)
    mid_k = len(up_rim) // 2
    fp["2.2"], fp["2.3"] = up_rim[mid_k], lo_rim[mid_k]
    fp["2.4"], fp["2.5"] = up_rim[-1], up_rim[0]
    x24 = P[up_rim[-1], 0]
    for fid, rim, sx in (("2.6", up_rim, 1), ("2.7", up_rim, -1), ("2.8", lo_rim, 1), ("2.9", lo_rim, -1)):
        fp[fid] = int(rim[np.argmin(np.abs(P[rim, 0] - sx * x24 / 2))])
    chin_band = mid_front[(P[mid_front, 1] < stom_y - 20) & (P[mid_front, 1] > stom_y - 40)]
    fp["2.10"] = int(chin_band[np.argmax(P[chin_band, 2])])
    fp["2.11"], fp["2.12"] = snap_dir((14, stom_y - 36, 86)), snap_dir((-14, stom_y - 36, 86))
    fp["2.13"], fp["2.14"] = snap_dir((50, -90, 12)), snap_dir((-50, -90, 12))
    for name, side, (u, d, pu, corner_out, corner_in, outer_u, outer_d) in (
        ("eye_l", 1, ("3.1", "3.3", "3.5", "3.7", "3.11", "3.13", "3.9")),
        ("eye_r", -1, ("3.2", "3.4", "3.6", "3.12", "3.8", "3.14", "3.10")),
    ):
        s = sb.slit(name)
        urim, lrim = sb.rim(name, True), sb.rim(name, False)
        ku = int(np.argmin(np.abs(P[urim, 0] - side * L.eye_c[0])))
        kd = int(np.argmin(np.abs(P[lrim, 0] - side * L.eye_c[0])))
        fp[u], fp[d] = urim[ku], lrim[kd]
        tag = "l" if side > 0 else "r"
        eb_part, eb_ids = parts[f"eyeball_{tag}"]
        fp[pu] = int(eb_ids[eb_part.subsets["pupil_centre"][0]])
        outer_col, inner_col = (s.c1, s.c0) if side > 0 else (s.c0, s.c1)
        fp[corner_out], fp[corner_in] = g.vid(s.row, outer_col), g.vid(s.row, inner_col)
        ex = side * L.eye_c[0]
        fp[outer_u] = snap((ex, L.eye_c[1] + 10.0, 86.0), groups[f"eyelid_upper_{tag}"])
        fp[outer_d] = snap((ex, L.eye_c[1] - 9.0, 85.0), np.union1d(groups[f"eyelid_lower_{tag}"], grid_ids))
        b = brow_curve(side)
        for fid, pt in zip(("4.1", "4.3", "4.5") if side > 0 else ("4.2", "4.4", "4.6"), (b[0], b[30], b[-1]),
                           strict=True):  # fmt: skip
            cand = groups[f"brow_{tag}"]
            fp[fid] = int(cand[np.argmin(np.linalg.norm(P[cand, :2] - pt, axis=1) - 0.001 * P[cand, 2])])
        fp["5.1" if side > 0 else "5.2"] = snap_dir((side * 40, -44, 74))
        fp["5.3" if side > 0 else "5.4"] = snap_dir((side * 47, -17, 80))
        ear_ids = part_ids[f"ear_{tag}"]
        ey = P[ear_ids, 1]
        yc = L.ear_c[1]
        fp["10.1" if side > 0 else "10.2"] = int(ear_ids[np.argmax(ey)])
        fp["10.3" if side > 0 else "10.4"] = int(ear_ids[np.argmin(P[ear_ids, 2] - 0.3 * side * P[ear_ids, 0])])
        fp["10.5" if side > 0 else "10.6"] = int(ear_ids[np.argmin(ey)])
        low, high = ear_ids[ey < yc - 16], ear_ids[ey > yc + 16]
        fp["10.7" if side > 0 else "10.8"] = int(low[np.argmin(side * P[low, 0] - 0.5 * P[low, 2])])
        fp["10.9" if side > 0 else "10.10"] = int(high[np.argmin(side * P[high, 0] - 0.5 * P[high, 2])])
        fp["9.1" if side > 0 else "9.2"] = snap((side * 17.5, -37.0, 98.0), groups["nose"])
        fp["9.5" if side > 0 else "9.4"] = snap((side * 11.0, -44.0, 96.0), grid_ids)
        fp["9.7" if side > 0 else "9.6"] = snap((side * 7.0, 2.0, 90.0), grid_ids)
        fp["9.13" if side > 0 else "9.14"] = snap((side * 7.0, -16.0, 100.0), groups["nose"])
        fp["11.3" if side > 0 else "11.2"] = snap_dir((side * 46, 52, 70))
    # mouth contour 8.x
    x83 = P[g.vid(mouth.row, mouth.c1 + 1), 0]
    fp["8.3"], fp["8.4"] = g.vid(mouth.row, mouth.c1 + 1), g.vid(mouth.row, mouth.c0 - 1)
    ups = np.flatnonzero(upper_side & is_grid & (z > 80))
    los = np.flatnonzero(lower_side & is_grid & (z > 80))

    def on_border(xt: float, upper: bool) -> int:
        among = ups if upper else los
        yt = upper_border(np.array([xt]), stom_y)[0] if upper else lower_border(np.array([xt]), stom_y)[0]
        return int(among[np.argmin(np.abs(P[among, 0] - xt) * 1.0 + np.abs(P[among, 1] - yt))])

    fp["8.1"], fp["8.2"] = on_border(0.0, True), on_border(0.0, False)
    fp["8.5"], fp["8.6"] = on_border(x83 / 2, True), on_border(-x83 / 2, True)
    fp["8.7"], fp["8.8"] = on_border(x83 / 2, False), on_border(-x83 / 2, False)
    fp["8.9"], fp["8.10"] = on_border(-6.0, True), on_border(6.0, True)
    # nose midline
    nose_mid = np.intersect1d(midline, groups["nose"])
    fp["9.3"] = int(nose_mid[np.argmax(P[nose_mid, 2])])
    fp["9.12"] = snap((0, -14.0, 106.0), nose_mid)
    fp["9.15"] = snap((0, -45.0, 99.0), midline)
    # teeth (front, midline)
    for fid_top, fid_bot, key in (("9.8", "9.10", "teeth_upper"), ("9.11", "9.9", "teeth_lower")):
        t_ids = part_ids[key]
        tp = P[t_ids]
        fr = t_ids[(np.abs(tp[:, 0]) < 0.6) & (tp[:, 2] > tp[:, 2].max() - 1.6)]
        fp[fid_top], fp[fid_bot] = int(fr[np.argmax(P[fr, 1])]), int(fr[np.argmin(P[fr, 1])])
    # tongue
    part, t_ids = parts["tongue"]
    fp["6.1"] = int(t_ids[0])
    tp = P[t_ids]
    centre = np.array([0.0, tp[:, 1].max(), tp[:, 2].mean()])
    fp["6.2"] = int(t_ids[np.argmin(np.linalg.norm(tp - centre, axis=1))])
    fp["6.3"], fp["6.4"] = int(t_ids[np.argmax(tp[:, 0])]), int(t_ids[np.argmin(tp[:, 0])])
    # skull
    fp["11.1"] = snap((0, L.hairline_y, 90), mid_front)
    fp["11.4"] = int(sb.top)
    fp["11.6"] = int(backline[np.argmin(P[backline, 2])])
    virtual = {"7.1": np.array(L.spine_top, float), "11.5": P[sb.top].copy()}
    missing: dict[str, str] = {}
    absent = [i for i in FEATURE_POINT_IDS if i not in fp and i not in virtual and i not in missing]
    assert not absent, absent
    pivots = {
        "eye_l": np.array(L.eye_c, float),
        "eye_r": np.array([-L.eye_c[0], L.eye_c[1], L.eye_c[2]]),
        "jaw": np.array(L.jaw_hinge, float),
        "head": np.array(L.spine_top, float),
    }
    return FaceMesh(
        points=P.astype(np.float64), triangles=triangles.astype(np.int64), colors=colors, groups=groups,
        feature_points=fp, virtual_points=virtual, missing=missing, name="default", pivots=pivots,
    )  # fmt: skip
