"""What the muscle overlays draw, computed from the face and the rig (no Qt, tested headless).

A parallel muscle is drawn as a sphere of radius R at its control point, or, in a family (a brow's three),
as a capsule of radius R round its stretch of the family's line: its falloff runs from that line and its share
from its neighbours' points to its own (`muscles.deform`); an orbicular muscle as its
control ellipse (dn = 1) and its outer ellipse (dn = R, axes a·√R and b·√R, since
dn = x²/a² + y²/b²), both laid on the face: each curve sample is pushed out along the ellipse
plane's normal to the front-most face vertex near it, so the curve is not hidden inside the skin. A lip
ring's corners also carry the skin round them when they rise (`muscles.deform.CORNER_REACH`, further straight
out): the curve of that reach round each corner, on the ring's own side (a half ring moves only its half), laid
on the face the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from muscles.deform import CORNER_REACH, CORNER_REACH_OUT
from muscles.model import (
    Family,
    corner_reach_towards,
    corner_side,
    ellipse_curve,
    ring_corners,
    rotation_2d,
    to_frame,
)

#: how far in front of an ellipse's plane the curve may be laid (mm): the lips, not the nose tip
MAX_LIFT = 12.0
#: lift above the skin (mm), so the curve is not z-fighting with it
SKIN_OFFSET = 0.6


@dataclass(frozen=True)
class MuscleShape:
    name: str
    kind: str  # "parallel" or "orbicular"
    centre: np.ndarray  # (3,) control point (parallel) or ellipse centre (orbicular)
    radius: float = 0.0  # parallel: R in mm
    line: np.ndarray | None = None  # parallel in a family: (k, 3) its stretch of the family's line, k = 2 or 3
    control_curve: np.ndarray | None = None  # orbicular: (n+1, 3) closed polyline, dn = 1
    outer_curve: np.ndarray | None = None  # orbicular: (n+1, 3), dn = R
    reach_curves: tuple[np.ndarray, ...] = ()  # orbicular: (k, 3) per corner, its rise's reach round it


def muscle_shapes(face, rig, names=None) -> dict[str, MuscleShape]:
    """Shapes of the rig's muscles (all, or the named ones), in the rig's order, on the neutral face."""
    points = np.asarray(face.points, dtype=np.float64)
    wanted = None if names is None else set(names)
    out: dict[str, MuscleShape] = {}
    for m in rig.muscles:
        if wanted is not None and m.name not in wanted:
            continue
        if m.kind == "parallel":
            out[m.name] = MuscleShape(m.name, "parallel", rig.fp_position(m.point, points), float(m.radius),
                                      line=_family_stretch(m, rig, points))  # fmt: skip
        else:
            centre = np.asarray(m.centre, dtype=np.float64)
            s = float(np.sqrt(m.outer_ratio))
            control = ellipse_curve(centre, m.a, m.b, m.angle, m.frame, n=128)
            outer = ellipse_curve(centre, m.a * s, m.b * s, m.angle, m.frame, n=128)
            out[m.name] = MuscleShape(
                m.name, "orbicular", centre,
                control_curve=lay_on_surface(control, points, centre, m.frame, m.depth),
                outer_curve=lay_on_surface(outer, points, centre, m.frame, m.depth),
                reach_curves=_reach_arcs(m, rig, points),
            )
    return out


def _family_stretch(m, rig, points: np.ndarray) -> np.ndarray | None:
    """A family muscle's stretch of its family's line: from the point before its own to the point after it
    (an end muscle's stretch ends at its own point), in order along the family's axis; None outside a family."""
    family = [x for x in rig.muscles if x.kind == "parallel" and m.family and x.family == m.family]
    if len(family) < 2:
        return None
    fam = Family.of([x.name for x in family], np.array([rig.fp_position(x.point, points) for x in family]))
    k = fam.ordered().index(m.name)
    return fam.line[max(k - 1, 0) : k + 2]


def _reach_arcs(m, rig, points: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per corner of a lip ring (`ring_corners`), the curve of its reach on the ring's side (longer straight out,
    `corner_reach_towards`), laid on the face."""
    mw0 = 1024 * float(rig.fapu.MW)
    arcs = []
    start = m.angle + {"upper": -0.5, "lower": 0.5}.get(m.half, 0.0) * np.pi  # the circle starts off the side
    corners = ring_corners(m, rig.feature_points, points)
    for q, i in corners.items():
        unit = ellipse_curve(points[i], 1.0, 1.0, start, m.frame, n=96) - points[i]
        reach = corner_reach_towards(unit, corner_side(points, corners, q), CORNER_REACH * mw0, CORNER_REACH_OUT * mw0)
        circle = lay_on_surface(points[i] + unit * reach[:, None], points, points[i], m.frame, m.depth)
        y = (to_frame(circle, m.centre, m.frame)[:, :2] @ rotation_2d(m.angle))[:, 1]
        side = np.ones(len(y), dtype=bool) if m.half == "all" else (y >= 0) if m.half == "upper" else (y < 0)
        arcs.append(circle[side])  # one run: the circle starts and ends on the other side
    return tuple(arcs)


def lay_on_surface(curve: np.ndarray, points: np.ndarray, centre: np.ndarray, frame: np.ndarray,
                   depth: float) -> np.ndarray:
    """Move each curve sample along the plane's normal onto the front-most skin near it (plus an offset).

    Candidates are the vertices from `depth` behind the plane to MAX_LIFT in front of it whose projection
    on the plane lies within a few mm of the sample; a sample with no candidate stays on the plane.
    """
    local = to_frame(points, centre, frame)
    keep = (local[:, 2] >= -max(depth, 1.0)) & (local[:, 2] <= MAX_LIFT)
    if not keep.any():
        return curve.copy()
    cand = local[keep]
    tree = cKDTree(cand[:, :2])
    c_local = to_frame(curve, centre, frame)
    radius = max(1.5, 0.04 * float(np.ptp(c_local[:, :2], axis=0).max()))
    normal = np.asarray(frame, dtype=np.float64)[2]
    lift = c_local[:, 2].copy()
    for i, nb in enumerate(tree.query_ball_point(c_local[:, :2], r=radius)):
        if nb:
            lift[i] = float(cand[nb, 2].max()) + SKIN_OFFSET
    # the front-most skin jumps where the curve crosses a fold: a short circular running mean keeps the
    # curve a curve (the last sample repeats the first, so it is left out of the ring and copied back)
    ring = lift[:-1]
    k = 5
    padded = np.concatenate([ring[-k:], ring, ring[:k]])
    smooth = np.convolve(padded, np.ones(2 * k + 1) / (2 * k + 1), mode="same")[k:-k]
    lift = np.append(smooth, smooth[0])
    return curve + normal * (lift - c_local[:, 2])[:, None]
