"""A small synthetic face with every group and feature point the rig uses, for tests and examples.

It is not meant to look like a person: a bulged height-field front with an eye opening, separate lips,
nose bump and ear flaps, a back shell, rigid eyeball spheres, a tongue and teeth plates. Its value is that its
geometry is known exactly (the feature points sit at round coordinates), so rig, deformer and renderer tests
do not depend on the generated default face.
"""

from __future__ import annotations

import numpy as np

from muscles.faces.mesh import FaceMesh

STEP = 2.5
EYE_X, EYE_R = 30.0, 12.0


def _front_z(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    base = 60.0 * np.sqrt(np.maximum(0.0, 1.0 - (x / 82.0) ** 2 - (y / 160.0) ** 2))
    nose = 18.0 * np.exp(-((x / 9.0) ** 2) - ((y + 22.0) / 14.0) ** 2)
    return base + nose


def _lip_half_height(x: np.ndarray, h: float) -> np.ndarray:
    return h * np.sqrt(np.clip(1.0 - (x / 27.0) ** 2, 0.0, 1.0))


def _sphere(centre: np.ndarray, r: float, n_lat: int = 36, n_lon: int = 36) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere whose pole points along +z (the gaze), so caps around the pole are iris and pupil."""
    pts = [centre + [0.0, 0.0, r]]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            pts.append(centre + r * np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]))
    pts.append(centre + [0.0, 0.0, -r])
    tris = []
    for j in range(n_lon):
        tris.append([0, 1 + j, 1 + (j + 1) % n_lon])
    for i in range(n_lat - 2):
        a0 = 1 + i * n_lon
        b0 = a0 + n_lon
        for j in range(n_lon):
            a, b = a0 + j, a0 + (j + 1) % n_lon
            c, d = b0 + j, b0 + (j + 1) % n_lon
            tris += [[a, c, d], [a, d, b]]
    last = len(pts) - 1
    base = 1 + (n_lat - 2) * n_lon
    for j in range(n_lon):
        tris.append([base + j, last, base + (j + 1) % n_lon])
    return np.array(pts), np.array(tris)


def synthetic_face() -> FaceMesh:
    """Build the synthetic test face (deterministic, about 12k vertices)."""
    xs = np.arange(-75.0, 75.0 + 1e-9, STEP)
    ys = np.arange(-150.0, 95.0 + 1e-9, STEP)
    gx, gy = np.meshgrid(xs, ys)  # rows = y
    fx, fy = gx.ravel(), gy.ravel()
    in_eye = (((np.abs(fx) - EYE_X) / 15.0) ** 2 + (fy / 5.0) ** 2) < 1.0 - 1e-9
    keep = ~in_eye
    ids = -np.ones(fx.size, dtype=np.int64)
    ids[keep] = np.arange(int(keep.sum()))
    px, py = fx[keep], fy[keep]
    pz = _front_z(px, py)
    upper = (np.abs(px) <= 26.0) & (py >= -60.0) & (py <= -60.0 + _lip_half_height(px, 8.0))
    lower = (np.abs(px) <= 26.0) & (py <= -62.5) & (py >= -62.5 - _lip_half_height(px, 10.0))
    pz = pz + np.where(upper | lower, 3.0, 0.0)
    front = np.column_stack([px, py, pz])
    nx, ny = len(xs), len(ys)
    tris = []
    for r in range(ny - 1):
        for c in range(nx - 1):
            a, b = r * nx + c, r * nx + c + 1
            d, e = (r + 1) * nx + c, (r + 1) * nx + c + 1
            q = ids[[a, b, d, e]]
            if (q < 0).any():
                continue
            if ys[r] == -62.5 and abs(xs[c]) <= 25.0 and abs(xs[c + 1]) <= 25.0:
                continue  # the mouth line: upper and lower lips are separate surfaces
            tris += [[q[0], q[1], q[3]], [q[0], q[3], q[2]]]
    tris = np.array(tris)
    n_front = len(front)
    back = front.copy()
    back[:, 2] = -front[:, 2] - 40.0
    back_tris = tris[:, ::-1] + n_front
    points = [front, back]
    triangles = [tris, back_tris]
    offset = 2 * n_front
    groups: dict[str, list[int]] = {}

    def add(name: str, idx) -> None:
        groups.setdefault(name, []).extend(int(i) for i in idx)

    fidx = np.arange(n_front)
    add("upper_lip", fidx[upper])
    add("lower_lip", fidx[lower])
    for s, sx in (("l", 1.0), ("r", -1.0)):
        ex = sx * px - EYE_X
        lid = ((ex / 18.0) ** 2 + (py / 11.0) ** 2 <= 1.0) & ~(np.abs(py) < 1e-9)
        add(f"eyelid_upper_{s}", fidx[lid & (py > 0)])
        add(f"eyelid_lower_{s}", fidx[lid & (py < 0)])
        brow = (np.abs(ex) <= 17.0) & (np.abs(py - (22.5 - 5.0 * (ex / 15.0) ** 2)) <= 2.6)
        add(f"brow_{s}", fidx[brow])
        add(f"cheek_{s}", fidx[((sx * px - 44.0) ** 2 + (py + 32.0) ** 2) <= 16.0**2])
        add(f"ear_{s}", fidx[(sx * px >= 69.0) & (py >= -30.0) & (py <= 15.0)])
        centre = np.array([sx * EYE_X, 0.0, float(_front_z(np.array([EYE_X]), np.array([0.0]))[0]) - EYE_R + 1.0])
        sp_pts, sp_tris = _sphere(centre, EYE_R)
        k = np.arange(len(sp_pts)) + offset
        cosang = (sp_pts[:, 2] - centre[2]) / EYE_R
        pupil = cosang > np.cos(np.radians(9.0))
        iris = (cosang > np.cos(np.radians(27.0))) & ~pupil
        add(f"eyeball_{s}", k[~pupil & ~iris])
        add(f"iris_{s}", k[iris])
        add(f"pupil_{s}", k[pupil])
        points.append(sp_pts)
        triangles.append(sp_tris + offset)
        offset += len(sp_pts)
    nose = (np.abs(px) < 15.0) & (py > -35.0) & (py < -2.5)
    add("nose", fidx[nose])
    add("forehead", fidx[py > 30.0])
    chin = (np.abs(px) < 20.0) & (py < -88.0) & (py >= -112.0)
    add("chin", fidx[chin])
    add("jaw", fidx[(np.abs(px) < 50.0) & (py < -75.0) & (py >= -112.0) & ~lower & ~chin])
    add("neck", fidx[py < -114.0])
    # tongue, teeth plates and a mouth interior patch behind the lips
    z_mouth = float(_front_z(np.array([0.0]), np.array([-61.0]))[0])
    for name, y0, z0, half_w in (("tongue", -66.0, z_mouth - 14.0, 17.5), ("teeth_upper", -59.0, z_mouth - 6.0, 20.0),
                                 ("teeth_lower", -64.0, z_mouth - 6.0, 20.0),
                                 ("mouth_interior", -61.0, z_mouth - 22.0, 25.0)):  # fmt: skip
        tx = np.arange(-half_w, half_w + 1e-9, STEP)
        tz = np.arange(-10.0, 0.0 + 1e-9, STEP) if name == "tongue" else np.array([0.0, -2.5])
        mx, mz = np.meshgrid(tx, tz)
        pts = np.column_stack([mx.ravel(), np.full(mx.size, y0), z0 + mz.ravel()])
        nxx = len(tx)
        t = []
        for r in range(len(tz) - 1):
            for c in range(nxx - 1):
                a, b, d, e = r * nxx + c, r * nxx + c + 1, (r + 1) * nxx + c, (r + 1) * nxx + c + 1
                t += [[a, e, b], [a, d, e]]
        add(name, np.arange(len(pts)) + offset)
        points.append(pts)
        triangles.append(np.array(t) + offset)
        offset += len(pts)
    P = np.vstack(points)
    T = np.vstack(triangles)
    all_skin = set(range(2 * n_front))
    others = set()
    for g in ("upper_lip", "lower_lip", "eyelid_upper_l", "eyelid_upper_r", "eyelid_lower_l", "eyelid_lower_r"):
        others |= set(groups.get(g, []))
    add("skin", sorted(all_skin - others))
    G = {k: np.unique(np.asarray(v, dtype=np.int64)) for k, v in groups.items()}

    def at(x: float, y: float, among: "np.ndarray | None" = None) -> int:
        cand = np.arange(n_front) if among is None else among
        d = (front[cand, 0] - x) ** 2 + (front[cand, 1] - y) ** 2
        return int(cand[int(np.argmin(d))])

    fp: dict[str, int] = {}
    targets = {
        "2.1": (0, -110), "2.10": (0, -95), "2.11": (12.5, -100), "2.12": (-12.5, -100), "2.13": (50, -85),
        "2.14": (-50, -85), "8.1": (0, -52.5), "8.2": (0, -72.5), "8.3": (27.5, -60), "8.4": (-27.5, -60),
        "8.5": (15, -55), "8.6": (-15, -55), "8.7": (15, -70), "8.8": (-15, -70), "8.9": (-5, -52.5),
        "8.10": (5, -52.5), "3.1": (30, 5), "3.2": (-30, 5), "3.3": (30, -5), "3.4": (-30, -5), "3.7": (45, 0),
        "3.8": (-15, 0), "3.11": (15, 0), "3.12": (-45, 0), "3.9": (30, -10), "3.10": (-30, -10),
        "3.13": (30, 10), "3.14": (-30, 10), "4.1": (15, 17.5), "4.2": (-15, 17.5), "4.3": (30, 22.5),
        "4.4": (-30, 22.5), "4.5": (45, 17.5), "4.6": (-45, 17.5), "5.1": (45, -40), "5.2": (-45, -40),
        "5.3": (42.5, -20), "5.4": (-42.5, -20), "9.1": (12.5, -30), "9.2": (-12.5, -30), "9.3": (0, -22.5),
        "9.4": (-10, -32.5), "9.5": (10, -32.5), "9.6": (-7.5, -5), "9.7": (7.5, -5), "9.12": (0, -12.5),
        "9.13": (5, -15), "9.14": (-5, -15), "9.15": (0, -32.5), "10.1": (75, 12.5), "10.2": (-75, 12.5),
        "10.3": (75, -10), "10.4": (-75, -10), "10.5": (75, -30), "10.6": (-75, -30), "10.7": (70, -27.5),
        "10.8": (-70, -27.5), "10.9": (70, 10), "10.10": (-70, 10), "11.1": (0, 60), "11.2": (-35, 55),
        "11.3": (35, 55), "11.4": (0, 95),
    }  # fmt: skip
    for k, (x, y) in targets.items():
        fp[k] = at(x, y)
    fp["2.2"] = at(0, -60, G["upper_lip"])
    fp["2.3"] = at(0, -62.5, G["lower_lip"])
    fp["2.4"] = at(25, -60, G["upper_lip"])
    fp["2.5"] = at(-25, -60, G["upper_lip"])
    fp["2.6"] = at(12.5, -60, G["upper_lip"])
    fp["2.7"] = at(-12.5, -60, G["upper_lip"])
    fp["2.8"] = at(12.5, -62.5, G["lower_lip"])
    fp["2.9"] = at(-12.5, -62.5, G["lower_lip"])
    for s, fid in (("l", "3.5"), ("r", "3.6")):
        pupil = G[f"pupil_{s}"]
        fp[fid] = int(pupil[np.argmax(P[pupil, 2])])
    tongue = G["tongue"]
    tz = P[tongue]
    fp["6.1"] = int(tongue[np.argmin(np.abs(tz[:, 0]) * 10 - tz[:, 2])])
    fp["6.2"] = int(tongue[np.argmin(np.abs(tz[:, 0]) + np.abs(tz[:, 2] - (tz[:, 2].max() - 5.0)))])
    fp["6.3"] = int(tongue[np.argmin(np.abs(tz[:, 0] - 15.0) + np.abs(tz[:, 2] - (tz[:, 2].max() - 5.0)))])
    fp["6.4"] = int(tongue[np.argmin(np.abs(tz[:, 0] + 15.0) + np.abs(tz[:, 2] - (tz[:, 2].max() - 5.0)))])
    fp["9.8"] = int(G["teeth_upper"][0])
    fp["9.10"] = int(G["teeth_upper"][-1])
    fp["9.9"] = int(G["teeth_lower"][0])
    fp["9.11"] = int(G["teeth_lower"][-1])
    pivots = {}
    for s, sx in (("l", 1.0), ("r", -1.0)):
        eye_z = float(_front_z(np.array([EYE_X]), np.array([0.0]))[0]) - EYE_R + 1.0
        pivots[f"eye_{s}"] = np.array([sx * EYE_X, 0.0, eye_z])
    pivots["jaw"] = np.array([0.0, -40.0, -30.0])
    colors = np.full((len(P), 3), (225, 190, 170), dtype=np.uint8)
    return FaceMesh(
        points=P, triangles=T.astype(np.int64), colors=colors, groups=G, feature_points=fp,
        virtual_points={"7.1": np.array([0.0, -35.0, -45.0])},
        missing={"11.5": "no hair on the synthetic face", "11.6": "no back-of-skull point"},
        name="synthetic", pivots=pivots,
    )  # fmt: skip
