"""Named vertex groups of a photo face: the regions the rig's knowledge rules talk about.

The rig (muscles/rig.py) says, for instance, that the upper half of the mouth never moves the lower
lip and that a brow never moves the eyelids under it. On a 3-D head those groups are parts of the
model; on a photograph they are regions drawn from the feature points: the lips between the seam and
the outer lip contour, the chin and jaw between the mouth and the jaw line, the nose inside its points,
the eyelids around each eye's ellipse, the brows along their three points.

Everything here works in image pixels (x right, y down) on the neutral wireframe.
"""

from __future__ import annotations

import numpy as np

from muscles.model import polyline_distance
from muscles.photo.mesh import PhotoMesh
from muscles.photo.plane import inside_polygon

UPPER_OUTER = ("8.4", "8.6", "8.9", "8.1", "8.10", "8.5", "8.3")
LOWER_OUTER = ("8.4", "8.8", "8.2", "8.7", "8.3")
NOSE = ("9.6", "9.14", "9.2", "9.4", "9.15", "9.5", "9.1", "9.13", "9.7")
BROWS = {"l": ("4.1", "4.3", "4.5"), "r": ("4.2", "4.4", "4.6")}
EYE_SIDE = {"l": "left", "r": "right"}


def _ids(mask: np.ndarray) -> np.ndarray:
    return np.nonzero(mask)[0].astype(np.int64)


def build_groups(mesh: PhotoMesh, points: dict[str, tuple[float, float]], es0: float) -> dict[str, np.ndarray]:
    """The rig's groups on the photo wireframe (only those the feature points can define)."""
    p = mesh.points
    fp = {k: np.asarray(v, dtype=np.float64) for k, v in points.items()}
    n = len(p)
    groups: dict[str, np.ndarray] = {}
    upper_side = np.zeros(n, dtype=bool)
    lower_side = np.zeros(n, dtype=bool)

    # lips: between the seam and the outer contour, on each side of the seam
    seam = p[mesh.seam_upper]
    if all(k in fp for k in ("8.1", "8.2", "8.3", "8.4")):
        up_line = np.array([fp[k] for k in UPPER_OUTER if k in fp])
        lo_line = np.array([fp[k] for k in LOWER_OUTER if k in fp])
        upper_poly = np.vstack([up_line, seam[::-1]])  # 8.4 .. 8.3 along the top, then back along the seam
        lower_poly = np.vstack([lo_line, seam[::-1]])
        grow = 0.6  # pixels: points on the contours belong to the lips
        near_up = polyline_distance(p, up_line) < grow
        near_lo = polyline_distance(p, lo_line) < grow
        upper_lip = inside_polygon(p, upper_poly) | near_up
        lower_lip = inside_polygon(p, lower_poly) | near_lo
        upper_lip[mesh.seam_upper] = True
        lower_lip[mesh.seam_lower] = True
        lower_lip[mesh.seam_upper[1:-1]] = False
        upper_lip[mesh.seam_lower[1:-1]] = False
        both = upper_lip & lower_lip
        upper_lip &= ~(both & (mesh.lowerness > 0.5))
        lower_lip &= ~(both & (mesh.lowerness <= 0.5))
        # the corners are the lips' common ends; the rig's mouth halves exclude each other's lip, so the
        # corners count as upper lip (the lower half's corner FAPs then reach them through the upper half)
        corners = list(mesh.seam_upper[[0, -1]]) + [mesh.feature_points[k] for k in ("8.3", "8.4")]
        upper_lip[corners] = True
        lower_lip[corners] = False
        groups["upper_lip"] = _ids(upper_lip)
        groups["lower_lip"] = _ids(lower_lip)
        upper_side |= upper_lip
        lower_side |= lower_lip

        # the chin and the jaw: from the lower lip down to the jaw line, between the mouth corners' verticals
        jaw_pts = [k for k in ("2.12", "2.1", "2.11") if k in fp]
        if len(jaw_pts) == 3:
            jaw_poly = np.vstack([lo_line, [fp["2.11"]], [fp["2.1"]], [fp["2.12"]]])
            jaw = inside_polygon(p, jaw_poly) & ~lower_lip & (mesh.lowerness > 0.5)
            jaw |= polyline_distance(p, np.array([fp["2.12"], fp["2.1"], fp["2.11"]])) < 0.6
            jaw[mesh.seam_upper] = False
            groups["jaw"] = _ids(jaw)
            lower_side |= jaw
            if "2.10" in fp:
                mid_y = 0.5 * (fp["2.10"][1] + fp["8.2"][1])
                groups["chin"] = _ids(jaw & (p[:, 1] >= mid_y))

    # nose
    nose_pts = [fp[k] for k in NOSE if k in fp]
    if len(nose_pts) >= 3:
        nose_poly = np.array(nose_pts)
        centre = nose_poly.mean(axis=0)
        ang = np.arctan2(nose_poly[:, 1] - centre[1], nose_poly[:, 0] - centre[0])
        nose_poly = nose_poly[np.argsort(ang)]
        nose_poly = centre + (nose_poly - centre) * 1.1
        groups["nose"] = _ids(inside_polygon(p, nose_poly) & ~upper_side & ~lower_side)

    # eyelids: each eye's ellipse out to a band of lid skin, split at its long axis
    for s, side in EYE_SIDE.items():
        if side not in mesh.eye_ellipses:
            continue
        centre, a, b, angle = mesh.eye_ellipses[side]
        c, sn = np.cos(angle), np.sin(angle)
        rel = p - centre
        u = rel[:, 0] * c + rel[:, 1] * sn
        v = -rel[:, 0] * sn + rel[:, 1] * c  # image y down: v < 0 is above the axis
        dn = (u / a) ** 2 + (v / b) ** 2
        upper = (dn <= 2.2) & (v < 0)
        lower = (dn <= 1.8) & (v >= 0)
        ball = mesh.eyeballs.get(side)
        if ball is not None and len(ball):
            # the eye itself lies under the lids: they slide over it (the rig keeps skin muscles off eyeballs)
            upper[ball] = False
            lower[ball] = False
            groups[f"eyeball_{s}"] = np.asarray(ball, dtype=np.int64)
        groups[f"eyelid_upper_{s}"] = _ids(upper)
        groups[f"eyelid_lower_{s}"] = _ids(lower)

    # brows: a band along each brow's three points
    for s, ids in BROWS.items():
        if all(k in fp for k in ids):
            line = np.array([fp[k] for k in ids])
            band = polyline_distance(p, line) < 0.1 * es0
            for lid in (f"eyelid_upper_{s}", f"eyelid_lower_{s}"):
                if lid in groups:
                    band[groups[lid]] = False
            groups[f"brow_{s}"] = _ids(band)
    return {k: v for k, v in groups.items() if len(v)}
