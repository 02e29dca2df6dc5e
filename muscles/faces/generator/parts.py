"""The separate meshes of the default head (eyeballs, teeth, tongue, ears) and the cups that close its skin.

Each builder returns a `Part` (points, triangles, colours and named vertex subsets, local indices), so the
generator can append them to the skin in a fixed order. Closed parts are oriented by their signed volume,
so every part ends up with outward normals whatever the parametrisation. A `cup` closes a loop of the skin's
own vertices (the ends of the lips' sleeves: the mouth's interior; of the lids' strips: the eye sockets), so
the skin is closed and one never sees into the head."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from muscles.faces.generator.layout import L

SCLERA = (236, 234, 228)
IRIS = (74, 104, 140)
IRIS_RIM = (40, 58, 84)
PUPIL = (12, 12, 14)
TEETH = (238, 232, 214)
GUM = (196, 110, 112)
TONGUE = (186, 88, 94)
INTERIOR = (58, 22, 28)


@dataclass
class Part:
    points: np.ndarray
    triangles: np.ndarray
    colors: np.ndarray
    subsets: dict[str, np.ndarray] = field(default_factory=dict)


def signed_volume(points: np.ndarray, tris: np.ndarray) -> float:
    a, b, c = points[tris[:, 0]], points[tris[:, 1]], points[tris[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def orient_outward(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Flip a closed, consistently wound surface if its normals point inwards."""
    return tris[:, ::-1].copy() if signed_volume(points, tris) < 0 else tris


def uv_sphere(thetas: np.ndarray, n_seg: int, back_pole: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit sphere with its front pole on +z: front pole, rings at polar angles `thetas`, optional back pole.

    Returns (points, triangles, theta per vertex); triangles wind outward.
    """
    phi = np.arange(n_seg) * (2 * np.pi / n_seg)
    pts = [np.array([[0.0, 0.0, 1.0]])]
    th = [np.array([0.0])]
    for t in thetas:
        pts.append(np.stack([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), np.full(n_seg, np.cos(t))], axis=1))
        th.append(np.full(n_seg, t))
    if back_pole:
        pts.append(np.array([[0.0, 0.0, -1.0]]))
        th.append(np.array([np.pi]))
    points = np.vstack(pts)
    theta = np.concatenate(th)
    ring = lambda i: 1 + i * n_seg + np.arange(n_seg)  # noqa: E731
    tris = []
    r0 = ring(0)
    tris.append(np.stack([np.zeros(n_seg, int), r0, np.roll(r0, -1)], axis=1))
    for i in range(len(thetas) - 1):
        a, b = ring(i), ring(i + 1)
        a1, b1 = np.roll(a, -1), np.roll(b, -1)
        tris.append(np.stack([a, b, b1], axis=1))
        tris.append(np.stack([a, b1, a1], axis=1))
    if back_pole:
        last = ring(len(thetas) - 1)
        pole = len(points) - 1
        tris.append(np.stack([np.full(n_seg, pole), np.roll(last, -1), last], axis=1))
    return points, np.vstack(tris).astype(np.int64), theta


def eyeball(center: np.ndarray) -> Part:
    """A 24 mm sphere looking along +z, rings on the pupil and iris edges so the colours stay crisp."""
    R, ri, rp = L.eyeball_radius, L.iris_radius, L.pupil_radius
    tp, ti = np.arcsin(rp / R), np.arcsin(ri / R)
    thetas = np.concatenate([
        np.linspace(tp / 3, tp, 3), [tp + 0.012], np.linspace(tp + 0.06, ti - 0.04, 5), [ti, ti + 0.015],
        np.linspace(ti + 0.15, np.pi - 0.15, 16),
    ])  # fmt: skip
    unit, tris, theta = uv_sphere(thetas, 36)
    pts = center + R * unit
    col = np.empty((len(pts), 3))
    col[:] = SCLERA
    iris = theta <= ti + 1e-9
    t = np.clip((theta - tp) / (ti - tp), 0, 1)[:, None]
    col[iris] = (np.array(IRIS) * (1 - t**3) + np.array(IRIS_RIM) * t**3)[iris]
    pupil = theta <= tp + 1e-9
    col[pupil] = PUPIL
    idx = np.arange(len(pts))
    return Part(pts, orient_outward(pts, tris), col.astype(np.uint8),
                {"eyeball": idx, "iris": idx[iris], "pupil": idx[pupil], "pupil_centre": np.array([0])})  # fmt: skip


def sweep(path: np.ndarray, frames: np.ndarray, section: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sweep a closed 2-D section (K,2) along path (S,3) with frames (S,2,3) into a capped tube."""
    S, K = len(path), len(section)
    u, v = section[None, :, 0, None], section[None, :, 1, None]
    pts = path[:, None, :] + u * frames[:, None, 0] + v * frames[:, None, 1]
    pts = pts.reshape(-1, 3)
    tris = []
    for s in range(S - 1):
        a = s * K + np.arange(K)
        b = a + K
        tris.append(np.stack([a, b, np.roll(b, -1)], axis=1))
        tris.append(np.stack([a, np.roll(b, -1), np.roll(a, -1)], axis=1))
    c0 = len(pts)
    c1 = c0 + 1
    pts = np.vstack([pts, path[0], path[-1]])
    ring0 = np.arange(K)
    ring1 = (S - 1) * K + np.arange(K)
    tris.append(np.stack([np.full(K, c0), ring0, np.roll(ring0, -1)], axis=1))  # wound like the tube's ends
    tris.append(np.stack([np.full(K, c1), np.roll(ring1, -1), ring1], axis=1))
    tris = np.vstack(tris).astype(np.int64)
    return pts, orient_outward(pts, tris)


def arch(z_front: float, n: int = 41, inset: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The dental arch (an ellipse arc in x-z seen from above): points, outward horizontal normals, parameter."""
    phi = np.linspace(-1.35, 1.35, n)
    ax, az = L.arch_half_width - inset, L.arch_depth - inset
    x = ax * np.sin(phi)
    z = z_front - inset - az * (1 - np.cos(phi))
    nrm = np.stack([np.sin(phi) / ax, np.zeros(n), np.cos(phi) / az], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return np.stack([x, np.zeros(n), z], axis=1), nrm, phi


def teeth(y_edge: float, z_front: float, upper: bool) -> Part:
    """A curved slab of teeth: the biting edge at y_edge, 10 mm tall, gum-coloured at the root."""
    path, nrm, _phi = arch(z_front - L.teeth_thickness / 2)
    h = L.teeth_height
    yc = y_edge + (h / 2 if upper else -h / 2)
    path[:, 1] = yc
    up = np.tile([0.0, 1.0, 0.0], (len(path), 1))
    frames = np.stack([nrm, up], axis=1)
    k = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    c, s = np.cos(k), np.sin(k)
    rounded = lambda t: np.sign(t) * np.abs(t) ** 0.4  # noqa: E731
    section = np.stack([rounded(c) * L.teeth_thickness / 2, rounded(s) * h / 2], 1)
    pts, tris = sweep(path, frames, section)
    col = np.empty((len(pts), 3))
    col[:] = TEETH
    root = (pts[:, 1] - y_edge) * (1 if upper else -1) > 0.72 * h
    col[root] = GUM
    return Part(pts, tris, col.astype(np.uint8), {"teeth": np.arange(len(pts))})


def tongue(tip: np.ndarray) -> Part:
    """A flattened ellipsoid lying on the floor of the mouth, its tip at `tip` (behind the teeth)."""
    rx, ry, rz = 17.0, 4.5, 21.0
    thetas = np.linspace(0.12, np.pi - 0.12, 18)
    unit, tris, _ = uv_sphere(thetas, 28)
    x, y, z = unit.T
    narrow = 0.55 + 0.45 * np.clip(1 - np.maximum(z, 0) ** 2, 0, 1)
    pts = np.stack([x * rx * narrow, np.where(y < 0, 0.6, 1.0) * y * ry, z * rz], axis=1)
    pts[:, 1] -= 0.08 * pts[:, 2] ** 2 / rz  # the front dips a little to the tip
    pts = pts + (tip - np.array([0.0, pts[0, 1] + 0.7, rz]))  # the body lies a little below the tip
    col = np.tile(np.array(TONGUE, float), (len(pts), 1))
    col *= (0.9 + 0.1 * (unit[:, 1:2] > 0))
    return Part(pts, orient_outward(pts, tris), col.astype(np.uint8), {"tongue": np.arange(len(pts))})


def cup(points: np.ndarray, loop: np.ndarray, rings: list[np.ndarray], pole: np.ndarray,
        first: int) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """A cup closing the closed ``loop`` of existing vertices (ids into ``points``): ``rings`` of new points
    (each as long as the loop, vertex j behind loop vertex j) going back to one ``pole``. Returns the new
    points (numbered from ``first``) and the triangles; each ring-to-ring cell is split along its shorter
    diagonal. The winding is the caller's to match (`wound_against`)."""
    n = len(loop)
    new = np.vstack([*rings, pole[None]])
    pts = np.vstack([points, new])
    ids = [np.asarray(loop, dtype=np.int64)] + [first + k * n + np.arange(n) for k in range(len(rings))]
    tip = first + len(rings) * n
    tris = []
    for a, b in zip(ids[:-1], ids[1:]):
        a1, b1 = np.roll(a, -1), np.roll(b, -1)
        short = np.sum((pts[a] - pts[b1]) ** 2, axis=1) <= np.sum((pts[a1] - pts[b]) ** 2, axis=1)
        for j in range(n):
            if short[j]:
                tris += [(a[j], a1[j], b1[j]), (a[j], b1[j], b[j])]
            else:
                tris += [(a[j], a1[j], b[j]), (a1[j], b1[j], b[j])]
    last = ids[-1]
    tris += [(last[j], last[(j + 1) % n], tip) for j in range(n)]
    return new, np.array(tris, dtype=np.int64)


def wound_against(tris: np.ndarray, existing: np.ndarray) -> np.ndarray:
    """``tris`` (a consistently wound patch sharing edges with the ``existing`` triangles) wound so that each
    shared edge is crossed once each way: the joined surface keeps one orientation."""
    def directed(t: np.ndarray) -> set:
        return set(map(tuple, np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]).tolist()))

    mine, theirs = directed(tris), directed(existing)
    same = len(mine & theirs)
    against = sum((b, a) in theirs for a, b in mine)
    if not same and not against:
        raise ValueError("the patch shares no edge with the surface it closes")
    return tris[:, ::-1].copy() if same > against else tris


def ellipsoid_point(centre: np.ndarray, radii: np.ndarray, phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Points of the mouth's half ellipsoid: ``phi`` from its back pole (π/2 at its widest), ``theta`` round
    its axis (0 towards +x, π/2 up)."""
    s = np.sin(phi)
    return centre + np.stack([radii[0] * s * np.cos(theta), radii[1] * s * np.sin(theta),
                              -radii[2] * np.cos(phi)], axis=-1)  # fmt: skip


def ear(center: np.ndarray, side: float, skin: tuple) -> Part:
    """A simple ear: a flattened shell with a raised rim (helix), a hollow concha and a narrower lobe."""
    thetas = np.linspace(0.1, np.pi - 0.1, 22)
    unit, tris, theta = uv_sphere(thetas, 36)
    sx, sy, sz = unit.T
    rho = np.sin(theta)
    W, H = L.ear_width / 2, L.ear_height / 2
    u = sx * W * (1.0 - 0.2 * np.clip(-sy, 0, 1) ** 2) * (1.0 + 0.08 * np.clip(sy, 0, 1))
    v = sy * H
    front = 9.0 * np.sqrt(np.clip(sz, 0, 1)) * rho**3 - 1.5
    back = -4.0 * np.abs(np.clip(sz, -1, 0)) ** 0.7 - 1.5
    w = np.where(sz >= 0, front, back)
    lobe = np.clip(-sy - 0.45, 0, 1)  # the lobe is solid, not hollow
    w = np.where(sz >= 0, w + 2.5 * lobe * (1 - rho), w)
    a_flare, a_tilt, a_lean = np.radians(18), np.radians(14), np.radians(12)
    u_dir = np.array([np.sin(a_flare), 0.0, -np.cos(a_flare)])  # backwards, the back edge standing out
    v_dir = np.array([np.sin(a_lean), np.cos(a_lean), 0.0])  # upwards, leaning out like the side of the skull
    v_dir -= (v_dir @ u_dir) * u_dir
    v_dir /= np.linalg.norm(v_dir)
    c, s = np.cos(a_tilt), np.sin(a_tilt)
    u_dir, v_dir = c * u_dir + s * v_dir, -s * u_dir + c * v_dir  # the top leans back
    w_dir = np.cross(u_dir, v_dir)
    left_centre = np.array([abs(center[0]), center[1], center[2]])
    pts = left_centre + u[:, None] * u_dir + v[:, None] * v_dir + w[:, None] * w_dir
    if side < 0:
        pts[:, 0] *= -1
    tris = orient_outward(pts, tris)
    col = np.tile(np.array(skin, float), (len(pts), 1))
    shade = np.clip(1.0 - 0.18 * (sz > 0) * (1 - rho**2), 0.8, 1.0)
    col *= shade[:, None]
    return Part(pts, tris, col.astype(np.uint8), {"ear": np.arange(len(pts))})
