"""The default head's shape as an implicit surface: smooth unions of ellipsoids, capsules and a neck.

Why implicit: smooth blends (`smin`) give anatomical transitions (nasion dip, labiomental fold, jaw line)
for free, and the generator only needs the zero set, which it samples by casting rays from a point inside
the head (`muscles.faces.generator.build`). Landmark positions (mm, standard axes) are in
`muscles.faces.generator.layout`; proportions follow ../shared/design/FACE.md (Farkas' adult averages).
"""

from __future__ import annotations

import numpy as np

from muscles.faces.generator.layout import L


def ellipsoid(p: np.ndarray, c, r) -> np.ndarray:
    """Approximate signed distance to an axis-aligned ellipsoid (Quilez's bound; exact on spheres)."""
    r = np.asarray(r, dtype=float)
    q = (p - np.asarray(c, dtype=float)) / r
    k0 = np.linalg.norm(q, axis=-1)
    k1 = np.linalg.norm(q / r, axis=-1)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-12)


def capsule(p: np.ndarray, a, b, ra: float, rb: float) -> np.ndarray:
    """Distance to a cone-capsule from a (radius ra) to b (radius rb); approximate, good for small taper."""
    a = np.asarray(a, dtype=float)
    ba = np.asarray(b, dtype=float) - a
    pa = p - a
    h = np.clip((pa @ ba) / (ba @ ba), 0.0, 1.0)
    return np.linalg.norm(pa - h[..., None] * ba, axis=-1) - (ra + (rb - ra) * h)


def smin(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum (smooth union) with blend width k mm."""
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def ssub(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Smooth subtraction: a minus b."""
    return -smin(-a, b, k)


def _mirror(p: np.ndarray) -> np.ndarray:
    """Fold x to |x| so that paired features are written once (the face is left/right symmetric)."""
    q = p.copy()
    q[..., 0] = np.abs(q[..., 0])
    return q


def jaw_mass(p: np.ndarray) -> np.ndarray:
    """Lower face: an ellipsoid narrowing towards the chin (the mandible seen from outside)."""
    z = p[..., 2]
    taper = 1.0 - 0.0045 * np.clip(z - 10.0, 0, 90)  # a U seen from below: narrow at the chin, wide at the angles
    q = p.copy()
    q[..., 0] = q[..., 0] / taper
    return ellipsoid(q, L.jaw_c, L.jaw_r)


def neck(p: np.ndarray) -> np.ndarray:
    """An elliptic column whose back slopes back below the jaw and whose base widens towards the shoulders
    (not a straight tube), with the sternocleidomastoids from behind the ears to the sternal notch."""
    y = p[..., 1]
    down = np.clip(L.neck_lean_from - y, 0.0, None)
    s = np.clip((y - L.neck_bottom) / 35.0, 0.0, 1.0)
    flare = (1.0 - s * s * (3 - 2 * s))
    rx = L.neck_r[0] + L.neck_flare[0] * flare
    rz = L.neck_r[1] + 0.5 * L.neck_back_slope * down + L.neck_flare[1] * flare
    cz = L.neck_c[2] - 0.5 * L.neck_back_slope * down
    d2 = np.sqrt((p[..., 0] / rx) ** 2 + ((p[..., 2] - cz) / rz) ** 2)
    side = (d2 - 1.0) * np.minimum(rx, rz)
    m = _mirror(p)
    scm = np.minimum(capsule(m, L.scm_a, L.scm_b, L.scm_r, L.scm_r), capsule(m, L.scm_b, L.scm_c, L.scm_r, 7.0))
    side = smin(side, scm, 9.0)
    side = -smin(-side, y - L.neck_bottom, 10.0)  # a rounded edge at the bottom cut
    return np.maximum(side, y - L.neck_top)


def nose(p: np.ndarray) -> np.ndarray:
    m = _mirror(p)
    d = capsule(p, L.nose_root, L.nose_bump, 5.0, 5.6)
    d = smin(d, capsule(p, L.nose_bump, L.nose_lobule, 5.6, 6.5), 3.0)
    d = smin(d, ellipsoid(p, L.nose_body_c, L.nose_body_r), 4.0)
    d = smin(d, ellipsoid(p, L.lobule_c, L.lobule_r), 3.0)
    d = smin(d, ellipsoid(p, L.nose_base_c, L.nose_base_r), 5.0)
    d = smin(d, ellipsoid(m, L.ala_c, L.ala_r), 5.0)
    d = smin(d, capsule(p, L.columella_a, L.columella_b, 3.5, 4.0), 5.0)
    return d


def head_sdf(p: np.ndarray) -> np.ndarray:
    """Signed distance (approximate, negative inside) of the skin surface, eyelid shells included."""
    m = _mirror(p)
    d = ellipsoid(p, L.cranium_c, L.cranium_r)
    d = smin(d, ellipsoid(p, L.midface_c, L.midface_r), 18.0)
    d = smin(d, jaw_mass(p), 16.0)
    d = smin(d, ellipsoid(m, L.cheekbone_c, L.cheekbone_r), 12.0)
    d = smin(d, ellipsoid(m, L.cheek_c, L.cheek_r), 22.0)
    d = smin(d, ellipsoid(p, L.brow_c, L.brow_r), 12.0)
    d = smin(d, ellipsoid(p, L.muzzle_c, L.muzzle_r), 14.0)
    r_mid = 0.5 * (L.mandible_r[0] + L.mandible_r[1])
    jaw_line = np.minimum(capsule(m, L.mandible_a, L.mandible_m, L.mandible_r[0], r_mid),
                          capsule(m, L.mandible_m, L.mandible_b, r_mid, L.mandible_r[1]))
    d = smin(d, jaw_line, L.mandible_blend)
    d = smin(d, capsule(m, L.chin_a, L.chin_b, *L.chin_r), L.chin_blend)
    d = smin(d, neck(p), L.neck_blend)
    # eye sockets, then the lid shells over the eyeballs
    d = ssub(d, ellipsoid(m, L.socket_c, L.socket_r), 7.0)
    d = smin(d, ellipsoid(m, L.eye_c, (L.lid_radius,) * 3), 2.5)
    # nose and lips
    d = smin(d, nose(p), 11.0)
    d = ssub(d, ellipsoid(m, L.nostril_c, L.nostril_r), 2.0)
    bent = p.copy()
    bent[..., 2] += p[..., 0] ** 2 / (2.0 * L.lip_bend)  # lips follow the dental arch
    d = smin(d, ellipsoid(bent, L.lip_upper_c, L.lip_upper_r), 4.5)
    d = smin(d, ellipsoid(bent, L.lip_lower_c, L.lip_lower_r), 4.5)
    return d
