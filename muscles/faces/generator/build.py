"""Generate the default face: `python -m muscles.faces.generator [OUT.npz]` (default assets/faces/default/face.npz).

No open face mesh with MPEG-4 feature points can be installed here, so the project builds its own. The skin
is a latitude/longitude grid cast onto an implicit head (`facegen_sdf`, numbers in `facegen_layout`), cut
along the lip contact line and opened at the eyes; eyeballs, teeth, tongue, the mouth interior and the ears
are separate meshes (`facegen_parts`). Everything is computed from fixed numbers in a fixed order (no
randomness), so every run writes the same bytes. See docs/face.md for the groups and feature points.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from muscles.faces.generator.grid import Grid, Slit, angles_of, cast_angles, make_angles, nearest_index, taubin
from muscles.faces.generator.layout import L
from muscles.faces.generator.neck import even_lower_grid
from muscles.faces.generator.parts import (
    INTERIOR,
    Part,
    cup,
    ear,
    ellipsoid_point,
    eyeball,
    teeth,
    tongue,
    wound_against,
)
from muscles.faces.mesh import DEFAULT_FACE_PATH, FaceMesh, save_face

SKIN = (222, 184, 160)
LIP = (184, 98, 96)
LIP_WET = (150, 70, 74)
BROW = (104, 74, 54)
NOSTRIL = (120, 76, 70)
N_HALF_COLUMNS = 72
N_ROWS = 92
SMOOTHING_ITERATIONS = 8
NECK_ROWS_CAST = 24  # the fan's lowest rows (under-chin, throat, neck, its flat bottom) ...
NECK_ROWS = 36  # ... become this many, re-spaced evenly along the columns (muscles.faces.generator.neck)
NECK_ROWS_EVEN = 28  # fully re-spaced up to this row, blending into the cast rows above
BAG_RADII = (21.0, 18.0, 20.0)  # the mouth interior's half ellipsoid (mm): 1 mm inside the cheeks at rest
BAG_RIM = np.radians(104.0)  # its front rim, from its back pole: a little past the half, near the cheeks
BAG_PHI = np.radians([104.0, 80.0, 56.0, 34.0, 16.0])  # its rings, the first joined to the lips' sleeves
BAG_CORNER_STRETCH = 1 / 3  # the rim's steps at the corners twice those in the middle
SOCKET_RADIUS = 12.5  # mm from the eye's pivot: the socket's rim, between the eyeball (12) and the lid shell (13)
SOCKET_LIFT, SOCKET_BACK = 6.0, 5.0  # its rim: this far up (lower lid: down) and back from the lid's edge
SOCKET_DEEP = 0.6  # its second ring: this far (in angle) from the rim to the back pole
CARUNCLE = (200, 128, 126)  # the socket's first ring (what shows in the eye's corners)
CONJUNCTIVA = (128, 64, 62)

_angles_of = angles_of


def _smooth_step(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * s))


def _margin_height(x: np.ndarray, upper: bool) -> np.ndarray:
    """The lid margin's height over the (left-side) x: an almond through the eye corners, tangent to the iris
    above and below the pupil (the neutral face's lids), the outer corner a little higher."""
    cx, ri = L.eye_c[0], L.iris_radius
    t = np.clip(np.where(x < cx, (x - cx) / (cx - L.eye_inner_x), (x - cx) / (L.eye_outer_x - cx)), -1, 1)
    lift = 1.2 * np.clip(t, 0, 1) ** 2
    if upper:
        return L.eye_c[1] + ri * (1 - t**2) ** 0.85 * (1 - 0.10 * t) + lift
    return L.eye_c[1] - ri * (1 - t**2) ** 0.85 * (1 + 0.12 * t) + lift


def _solve_margin(table: np.ndarray, H: np.ndarray, sign: float, upper: bool) -> np.ndarray:
    """Per column, the row shift (from the candidates H, rim points in `table` (cols, len(H), 3)) that puts
    the rim on the margin. x moves with the shift, so the target is re-evaluated a few times."""
    h = np.zeros(len(table))
    for _ in range(5):
        x = sign * np.array([np.interp(hh, H, tb[:, 0]) for hh, tb in zip(h, table, strict=True)])
        tg = _margin_height(x, upper)
        if upper:
            h = np.array([np.interp(g, tb[:, 1], H) for g, tb in zip(tg, table, strict=True)])
        else:
            h = np.array([np.interp(-g, -tb[:, 1], H) for g, tb in zip(tg, table, strict=True)])
    return h


class SkinBuilder:
    """Lays out the skin grid, its slits, the eye openings and the inner sleeves of lips and lids."""

    def __init__(self) -> None:
        az, el = make_angles(N_HALF_COLUMNS, N_ROWS)
        k = np.linspace(0.0, NECK_ROWS_CAST, NECK_ROWS, endpoint=False)  # more rows below the chin
        el = np.concatenate([np.interp(k, np.arange(NECK_ROWS_CAST + 1), el[: NECK_ROWS_CAST + 1]),
                             el[NECK_ROWS_CAST:]])  # fmt: skip
        self.grid = Grid(az, el, [])
        R, C = self.grid.shape
        self.A = np.tile(az, (R, 1))
        self.E = np.tile(el[:, None], (1, C))
        self._make_slits()

    # -- slits -------------------------------------------------------------------------------------
    def _make_slits(self) -> None:
        g = self.grid
        _, e_m = _angles_of((0, L.stomion_y, 95))
        a_corner, _ = _angles_of((L.mouth_corner_x, L.stomion_y, 86))
        row = nearest_index(g.el, e_m)
        c1 = nearest_index(g.az, a_corner)
        c0 = nearest_index(g.az, -g.az[c1])
        g.slits.append(Slit("mouth", row, c0, c1))
        _, e_e = _angles_of((L.eye_c[0], L.eye_c[1], L.eye_c[2] + L.lid_radius))
        row = nearest_index(g.el, e_e)
        a_in, _ = _angles_of((L.eye_inner_x, 0, 84))
        a_out, _ = _angles_of((L.eye_outer_x, 0, 78))
        ci, co = nearest_index(g.az, a_in), nearest_index(g.az, a_out)
        g.slits.append(Slit("eye_l", row, ci, co))
        g.slits.append(Slit("eye_r", row, nearest_index(g.az, -g.az[co]), nearest_index(g.az, -g.az[ci])))

    def slit(self, name: str) -> Slit:
        return next(s for s in self.grid.slits if s.name == name)

    # -- eye openings in parameter space ----------------------------------------------------------------
    def open_eyes(self) -> None:
        """Move rows above/below each eye slit so the lid margins form an almond tangent to the iris."""
        self.h_up: dict[str, np.ndarray] = {}
        self.h_dn: dict[str, np.ndarray] = {}
        H = np.linspace(0.0, 0.2, 41)
        for name, sign in (("eye_l", 1.0), ("eye_r", -1.0)):
            s = self.slit(name)
            cols = np.array(list(s.inner_cols))
            e0 = self.grid.el[s.row]
            az = self.grid.az[cols]
            y_up = cast_angles(np.repeat(az, len(H)), np.tile(e0 + H, len(cols))).reshape(len(cols), len(H), 3)
            y_dn = cast_angles(np.repeat(az, len(H)), np.tile(e0 - H, len(cols))).reshape(len(cols), len(H), 3)
            hu, hd = _solve_margin(y_up, H, sign, True), _solve_margin(y_dn, H, sign, False)
            self.h_up[name], self.h_dn[name] = hu, hd
            w_up, w_dn = 0.30, 0.26
            for c, a, b in zip(cols, hu, hd, strict=True):
                col_e = self.E[:, c]
                above = np.arange(len(col_e)) >= s.row
                col_e = np.where(above, col_e + a * _smooth_step((col_e - e0) / w_up),
                                 col_e - b * _smooth_step((e0 - col_e) / w_dn))  # fmt: skip
                self.E[:, c] = col_e
            s.lower_e = {int(c): e0 - b for c, b in zip(cols, hd, strict=True)}

    # -- geometry -----------------------------------------------------------------------------------
    def build(self) -> dict:
        g = self.grid
        R, C = g.shape
        self.open_eyes()
        params = [(self.A.ravel(), self.E.ravel())]
        dup_params = []
        next_id = R * C
        for s in g.slits:
            for c in s.inner_cols:
                s.dup[c] = next_id
                next_id += 1
                e = getattr(s, "lower_e", {}).get(c, g.el[s.row])
                dup_params.append((g.az[c], e))
        dp = np.array(dup_params)
        params.append((dp[:, 0], dp[:, 1]))
        params.append((np.zeros(2), np.array([np.pi / 2, -np.pi / 2])))
        pts = cast_angles(np.concatenate([a for a, _ in params]), np.concatenate([e for _, e in params]))
        self.top, self.bottom = next_id, next_id + 1
        self.n_grid = next_id + 2
        pts = even_lower_grid(pts, g, self.bottom, NECK_ROWS, NECK_ROWS_EVEN)
        tris = self._grid_triangles(pts)
        pinned = [self.top, self.bottom]
        for s in g.slits:
            pinned += self.rim(s.name, True) + self.rim(s.name, False)
        pts = taubin(pts, tris, np.array(pinned), iterations=SMOOTHING_ITERATIONS)
        return {"points": pts, "triangles": tris}

    @staticmethod
    def _quad(v00, v01, v10, v11, mirror: bool, pts: np.ndarray | None = None) -> list[tuple[int, int, int]]:
        """Two triangles of a grid cell, split along its shorter diagonal (no long slivers, no seam down the
        midline); on a tie, along the diagonal that mirrors the other half's."""
        if pts is not None:
            d1 = np.sum((pts[v00] - pts[v11]) ** 2)
            d2 = np.sum((pts[v01] - pts[v10]) ** 2)
            if abs(d1 - d2) > 1e-6 * (d1 + d2):
                mirror = d2 < d1
        if mirror:
            out = [(v00, v01, v10), (v01, v11, v10)]
        else:
            out = [(v00, v01, v11), (v00, v11, v10)]
        return [t for t in out if len(set(t)) == 3]

    def _grid_triangles(self, pts: np.ndarray) -> np.ndarray:
        g = self.grid
        R, C = g.shape
        by_row = {}
        for s in g.slits:
            by_row.setdefault(s.row, []).append(s)

        def lower_copy(r: int, c: int) -> int:
            for s in by_row.get(r, []):
                if c in s.dup:
                    return s.dup[c]
            return g.vid(r, c)

        tris = []
        for r in range(R - 1):
            for c in range(C):
                c2 = (c + 1) % C
                mirror = g.az[c] < 0 and g.az[c2] <= 0
                v00, v01 = g.vid(r, c), g.vid(r, c2)
                v10, v11 = lower_copy(r + 1, c), lower_copy(r + 1, c2)
                tris += self._quad(v00, v01, v10, v11, mirror, pts)
        for c in range(C):
            c2 = (c + 1) % C
            tris.append((g.vid(R - 1, c), g.vid(R - 1, c2), self.top))
            tris.append((g.vid(0, c2), g.vid(0, c), self.bottom))
        return np.array(tris, dtype=np.int64)

    def rim(self, name: str, upper: bool) -> list[int]:
        """Vertex ids along a slit rim from end column to end column (ends shared by both rims)."""
        s = self.slit(name)
        g = self.grid
        ids = [g.vid(s.row, s.c0)]
        ids += [g.vid(s.row, c) if upper else s.dup[c] for c in s.inner_cols]
        ids.append(g.vid(s.row, s.c1))
        return ids


def sleeve_triangles(rim: list[int], rows: list[list[int]], upper: bool, mirror_at: np.ndarray) -> list:
    """Strips continuing a rim inwards: rows[0] next to the rim. Upper rims continue 'downwards' in the
    grid's sense (the sleeve lies below the rim), lower rims 'upwards', which keeps the winding outward."""
    chain = [rim] + rows
    out = []
    for k in range(len(chain) - 1):
        near, far = chain[k], chain[k + 1]
        lo, hi = (far, near) if upper else (near, far)
        for j in range(len(rim) - 1):
            v00, v01, v10, v11 = lo[j], lo[j + 1], hi[j], hi[j + 1]
            if mirror_at[j]:
                cand = [(v00, v01, v10), (v01, v11, v10)]
            else:
                cand = [(v00, v01, v11), (v00, v11, v10)]
            out += [t for t in cand if len(set(t)) == 3]
    return out


def build_face() -> FaceMesh:
    sb = SkinBuilder()
    geo = sb.build()
    pts: list[np.ndarray] = [geo["points"]]
    tris: list[np.ndarray] = [geo["triangles"]]
    n = len(geo["points"])
    skin_pts = geo["points"]
    extra_color: dict[int, tuple] = {}

    def add_points(p: np.ndarray) -> np.ndarray:
        nonlocal n
        pts.append(p)
        ids = np.arange(n, n + len(p))
        n += len(p)
        return ids

    # --- mouth sleeves (lip inner surfaces going into the mouth)
    up_rim, lo_rim = sb.rim("mouth", True), sb.rim("mouth", False)
    rim_xyz = skin_pts[up_rim]
    t = np.clip(rim_xyz[:, 0] / max(abs(rim_xyz[0, 0]), abs(rim_xyz[-1, 0])), -1, 1)
    taper = np.sqrt(np.clip(1 - t**2, 0, 1))
    steps = [(0.4, -1.6), (1.4, -3.2), (2.8, -4.7), (4.8, -6.1), (7.3, -7.3), (10.0, -8.2)]
    mirror_at = (rim_xyz[:-1, 0] + rim_xyz[1:, 0]) / 2 < 0
    sleeve_ids = {}
    sleeve_end = {}
    for upper, rim in ((True, up_rim), (False, lo_rim)):
        rows = []
        for k, (dy, dz) in enumerate(steps):
            p = skin_pts[rim].copy()
            p[:, 1] += (dy if upper else -dy) * taper
            p[:, 2] += dz * taper**0.5
            ids = add_points(p[1:-1])
            row = [rim[0]] + list(ids) + [rim[-1]]
            rows.append(row)
            for i in ids:
                extra_color[int(i)] = LIP_WET if k < 2 else INTERIOR
        tris.append(np.array(sleeve_triangles(rim, rows, upper, mirror_at), dtype=np.int64))
        sleeve_ids[upper] = [i for r in rows for i in r[1:-1]]
        sleeve_end[upper] = rows[-1]

    # --- eyelid sleeves (the lid margin's thickness, down to the eyeball)
    lid_sleeves = {}
    lid_end = {}
    for name, side in (("eye_l", 1.0), ("eye_r", -1.0)):
        centre = np.array([side * L.eye_c[0], L.eye_c[1], L.eye_c[2]])
        for upper in (True, False):
            rim = sb.rim(name, upper)
            p = skin_pts[rim[1:-1]]
            d = p - centre
            q = centre + d * ((L.eyeball_radius + 0.25) / np.linalg.norm(d, axis=1, keepdims=True))
            ids = add_points(q)
            row = [rim[0]] + list(ids) + [rim[-1]]
            rx = skin_pts[rim][:, 0]
            m_at = (rx[:-1] + rx[1:]) / 2 < 0
            tris.append(np.array(sleeve_triangles(rim, [row], upper, m_at), dtype=np.int64))
            lid_sleeves[(name, upper)] = ids
            lid_end[(name, upper)] = row
            for i in ids:
                extra_color[int(i)] = (196, 140, 130)

    points_skin_total = np.vstack(pts)
    # --- parts
    parts: dict[str, tuple[Part, np.ndarray]] = {}

    def add_part(key: str, part: Part) -> np.ndarray:
        ids = add_points(part.points)
        tris.append(part.triangles + ids[0])
        parts[key] = (part, ids)
        return ids

    for name, side in (("l", 1.0), ("r", -1.0)):
        add_part(f"eyeball_{name}", eyeball(np.array([side * L.eye_c[0], L.eye_c[1], L.eye_c[2]])))
    stom = skin_pts[up_rim[len(up_rim) // 2]]
    z_front = stom[2] - L.teeth_behind_lips
    edge = stom[1] - L.teeth_below_stomion
    add_part("teeth_upper", teeth(edge, z_front, True))
    add_part("teeth_lower", teeth(edge, z_front - 1.2, False))
    tip = np.array([0.0, edge, z_front - L.teeth_thickness - 1.5])
    add_part("tongue", tongue(tip))
    skin_tris = np.vstack(tris)

    def add_cup(key: str, loop: list[int], rings: list[np.ndarray], pole: np.ndarray, colors: np.ndarray) -> None:
        new, t = cup(np.vstack(pts), np.array(loop), rings, pole, n)
        tris.append(wound_against(t, skin_tris))
        parts[key] = (Part(new, np.zeros((0, 3), np.int64), colors.astype(np.uint8)), add_points(new))

    # --- the mouth's interior: a half ellipsoid behind the teeth, joined to the ends of the lips' sleeves (the
    # loop: the upper sleeve's end from corner to corner, the lower's back), so the mouth is a closed bag
    loop = sleeve_end[True] + sleeve_end[False][::-1][1:-1]
    # round the bag's axis evenly by the rows' vertex counts (by x, the rings bunched at the corners, where
    # the two lips' muscles pull apart, and folded)
    # the rim's steps twice as long at the corners as in the middle: there the two lips' halves meet and pull
    # apart (pressed lips), and 1 mm apart they folded
    m = len(sleeve_end[True]) - 1
    t = np.arange(m + 1) / m
    t = t + BAG_CORNER_STRETCH * np.sin(2 * np.pi * t) / (2 * np.pi)
    theta = np.concatenate([np.pi * (1 - t), -np.pi * t[1:-1]])
    bag_c, radii = np.array([0.0, stom[1], stom[2] - 22.0]), np.array(BAG_RADII)  # its axis on the mouth line
    rings = [ellipsoid_point(bag_c, radii, np.full(len(loop), phi), theta) for phi in BAG_PHI]
    depth = np.concatenate([np.full(len(loop), phi) for phi in BAG_PHI] + [[0.0]])
    shade = 0.75 + 0.25 * (1 - np.cos(depth)) / 2  # dark towards the back
    add_cup("mouth_interior", loop, rings, bag_c - [0, 0, radii[2]], np.array(INTERIOR) * shade[:, None])
    # the bag's rim belongs to the lips' sleeves, each half to its lip: the lips' muscles split the interior
    # by their own plane, which leans back, and its rim folded where that plane crossed it (PP, FF)
    rim = parts["mouth_interior"][1][: len(loop)]
    k = np.arange(len(loop))
    sleeve_ids[True] += rim[(k > 0) & (k < m)].tolist()
    sleeve_ids[False] += rim[k > m].tolist()
    # --- the eye sockets: each lid's sleeve ends on the eyeball; the two ends (corner to corner) are joined by a
    # cup round the back of the eyeball, so the eye's corners show the socket (caruncle-pink), not the skull
    for name, side in (("eye_l", 1.0), ("eye_r", -1.0)):
        centre = np.array([side * L.eye_c[0], L.eye_c[1], L.eye_c[2]])
        up_row = lid_end[(name, True)]
        loop = up_row + lid_end[(name, False)][::-1][1:-1]
        k = np.arange(len(loop))
        corner = (k == 0) | (k == len(up_row) - 1)
        lift = np.where(corner, 0.0, np.where(k < len(up_row), SOCKET_LIFT, -SOCKET_LIFT))
        rel = np.vstack(pts)[loop] - centre
        # the rim straight above each upper lid's edge (below each lower's) and back: as a lid closes its edge
        # moves away from the still socket, and where it flattens towards the corners the triangles between
        # keep their shape (a rim beside the edge, towards the eye's axis, was squashed: `muscles.lids.untangle`
        # then held the lid open there). Behind the corners straight back: the upper lid's last edge vertex at
        # the outer corner passes the corner's height as it closes, and untangle keeps its weight at 0.15 (0.32
        # with open strips); rims far below and above that corner, which spared it, stuck out of the skin, and
        # so did one straight behind it at its own distance from the eye (the temple curves back there)
        v = rel + np.stack([np.zeros(len(loop)), lift, np.full(len(loop), -SOCKET_BACK)], axis=1)
        r = np.linalg.norm(v, axis=1, keepdims=True)
        x = np.abs(np.vstack(pts)[loop, 0])
        inner = corner & (x < x[corner].max())  # the inner corner (nearer the midline) keeps its depth
        rim = v / r * np.where(inner[:, None], np.maximum(r, SOCKET_RADIUS), SOCKET_RADIUS)
        u = rim / np.linalg.norm(rim, axis=1, keepdims=True)
        alpha, beta = np.arccos(np.clip(u[:, 2], -1, 1)), np.arctan2(u[:, 1], u[:, 0])
        a = alpha + (np.pi - alpha) * SOCKET_DEEP
        deep = SOCKET_RADIUS * np.stack([np.sin(a) * np.cos(beta), np.sin(a) * np.sin(beta), np.cos(a)], axis=1)
        col = np.array([CARUNCLE] * len(loop) + [CONJUNCTIVA] * (len(loop) + 1))
        add_cup(f"eye_socket_{name[-1]}", loop, [centre + rim, centre + deep], centre - [0, 0, SOCKET_RADIUS], col)
    for name, side in (("l", 1.0), ("r", -1.0)):
        c = np.array([side * L.ear_c[0], L.ear_c[1], L.ear_c[2]])
        add_part(f"ear_{name}", ear(c, side, SKIN))

    points = np.vstack(pts)
    triangles = np.vstack(tris)
    from muscles.faces.generator.paint import assemble  # noqa: PLC0415

    return assemble(sb, points, triangles, points_skin_total, extra_color, sleeve_ids, lid_sleeves, parts)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else DEFAULT_FACE_PATH
    out.parent.mkdir(parents=True, exist_ok=True)
    face = build_face()
    save_face(face, out)
    print(f"wrote {out}: {face.n_vertices} vertices, {len(face.triangles)} triangles, "
          f"{len(face.feature_points)} feature points on vertices, {len(face.virtual_points)} virtual, "
          f"{len(face.missing)} missing")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
