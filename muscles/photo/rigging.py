"""The project's rig on a photo face, adapted to a flat picture.

`photo_rig` builds the default layout (`muscles.rig_build.build_rig`) for the photo's FaceMesh, then changes
what a photograph needs: parallel muscles at the mouth corners, lip ellipses that enclose their control
points, mouth halves that take their side from the wireframe, and the user's tweaks from the photo file.
"""

from __future__ import annotations

import numpy as np

from codec.faps import fap_name
from muscles.faces.mesh import FaceMesh
from muscles.rig import Rig
from muscles.rig_build import LID_RATIO, build_rig

#: The mouth corners on a photograph: one parallel muscle per corner, driven by the inner and the outer
#: corner FAPs (inner FAPs: share 1 - λ, outer: share λ, λ = where a vertex lies between the inner and the
#: outer lip contour, 1 on the skin). name -> (point, inner FAPs, outer FAPs, inner contour, outer contour).
CORNERS = {
    "photo_corner_l": ("8.3", (6, 12), (53, 59)),
    "photo_corner_r": ("8.4", (7, 13), (54, 60)),
}
CORNER_FAPS = frozenset(f for _, inner, outer in CORNERS.values() for f in inner + outer)
#: Corner radius as a fraction of MW0: the smile's pull reaches the cheek, not the ear.
CORNER_SIZE = 0.45
#: Muscles that act on one side of the lip line only. A photograph's side is the wireframe's `lowerness`
#: (0 above the lip line, 1 below, blended beside the corners), so the jaw never drags the cheeks above
#: the mouth and the band beside each corner stretches smoothly instead of shearing.
SIDES = {"jaw": "lower", "chin": "lower", "mouth_lower": "lower", "push_lower_lip": "lower",
         "mouth_upper": "upper", "push_upper_lip": "upper"}  # fmt: skip
#: How far from each lip corner the jaw's pull reaches its full strength (fraction of MW0).
JAW_TAPER = 0.3
INNER_CONTOUR = ("2.5", "2.7", "2.2", "2.6", "2.4", "2.8", "2.3", "2.9", "2.5")
OUTER_CONTOUR = ("8.4", "8.6", "8.9", "8.1", "8.10", "8.5", "8.3", "8.7", "8.2", "8.8", "8.4")


def rig_tweaks(fm: FaceMesh, rig: Rig) -> dict[str, dict[str, float]]:
    """The photo file's ``rig`` entry for a tuned rig: each FAP whose parallel muscle's radius was changed."""
    from muscles.rig import ParallelMuscle  # noqa: PLC0415

    base = {m.name: m for m in photo_rig(fm, tweaks=False).muscles}
    out: dict[str, dict[str, float]] = {}
    for m in rig.muscles:
        b = base.get(m.name)
        if isinstance(m, ParallelMuscle) and isinstance(b, ParallelMuscle) and abs(m.radius - b.radius) > 1e-9:
            for f in m.faps:
                out[fap_name(f)] = {"R": round(float(m.radius), 3)}
    return out


def photo_rig(fm: FaceMesh, tweaks: bool = True) -> Rig:
    """The default rig layout fitted to the photo's feature points, adapted to a flat picture, plus tweaks.

    Why the corners change: the layout's mouth is two orbicular muscles around one fitted ellipse; on a
    smiling or flat-lipped photograph that ellipse is long and thin, so a corner FAP's weight falls from
    1 to 0 within a few pixels above the corner and the cheek shears. On a photo the corners are parallel
    muscles (round reach of CORNER_SIZE × MW0) and the orbicular halves keep the mid-lip FAPs. A photo's eye
    is its outline drawn flat, so its lids' rings keep the eye's proportions (`LID_RATIO`), not the 3-D lid's
    reach in ES0: set by that, the demo's upper lid folded closing at 735 instead of 826.
    """
    from codec.faps import fap  # noqa: PLC0415
    from muscles.rig import Control, ParallelMuscle, Rules  # noqa: PLC0415

    rig = build_rig(fm, face_ref=fm.name)
    for m in rig.muscles:
        if m.kind == "orbicular" and m.name.startswith("eyelid_"):
            m.outer_ratio = LID_RATIO[m.half]
        if m.kind == "orbicular" and m.name.startswith("mouth_"):
            m.half = "all"  # the side comes from the wireframe's lowerness (SIDES), not the fitted ellipse
            _enclose_controls(m, fm)
            m.controls = [Control(c.point, [f for f in c.faps if f not in CORNER_FAPS]) for c in m.controls]
            m.inner = [Control(c.point, [f for f in c.faps if f not in CORNER_FAPS]) for c in m.inner]
    mw0 = rig.fapu.MW * 1024.0
    for name, (point, inner, outer) in CORNERS.items():
        if point in fm.feature_points:
            rig.muscles.append(
                ParallelMuscle(name, point, CORNER_SIZE * mw0, list(inner + outer), Rules(), unit="MW")
            )
    for key, t in (fm.photo.rig if tweaks else {}).items():
        number = fap(key).number
        for m in rig.muscles:
            if number in m.all_faps() and "R" in t and isinstance(m, ParallelMuscle):
                m.radius = float(t["R"])
    return rig


def _enclose_controls(m, fm: FaceMesh) -> None:
    """Grow a fitted lip ellipse until every control point lies on or inside it.

    A smiling or asymmetric mouth is no ellipse: the least-squares fit leaves some lip points just outside,
    where the orbicular falloff has already begun, and those points would move less than their FAP asks.
    """
    from muscles.model import ellipse_distance, rotation_2d, to_frame  # noqa: PLC0415

    ids = [fm.feature_points[c.point] for c in m.controls if c.point in fm.feature_points]
    if not ids:
        return
    xy = to_frame(fm.points[ids], m.centre, m.frame)[:, :2] @ rotation_2d(m.angle)
    worst = float(ellipse_distance(xy[:, 0], xy[:, 1], m.a, m.b).max())
    if worst > 1.0:
        grow = np.sqrt(worst) * 1.001
        m.a, m.b = m.a * grow, m.b * grow
