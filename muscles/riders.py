"""Riders: vertex groups that move as the skin they grow from (`Rig.attached`: the ICT head's lashes on its lids).

Hair cards are thin sheets; bent by the muscles' smooth weights they crumple. A rider vertex instead copies the
motion of one anchor vertex, the one nearest it at rest among the anchors at the seam (those within
`SEAM` mm of the riders' closest approach), so a lash's root and its tip both go with the lid margin.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

#: mm: anchor vertices this much farther from the riders than the nearest one still count as the seam
SEAM = 1.0


class Riders:
    """Rider and anchor vertex ids of a rig's ``attached`` groups; `apply` moves the riders."""

    def __init__(self, rig, points0: np.ndarray) -> None:
        riders, anchors = [], []
        for rider, anchor in rig.attached.items():
            r_ids = rig.groups[rider]
            a_ids = np.setdiff1d(rig.groups[anchor], r_ids)
            if not (len(r_ids) and len(a_ids)):
                continue
            gap = cKDTree(points0[r_ids]).query(points0[a_ids])[0]
            a_ids = a_ids[gap <= gap.min() + SEAM]
            riders.append(r_ids)
            anchors.append(a_ids[cKDTree(points0[a_ids]).query(points0[r_ids])[1]])
        self.riders = np.concatenate(riders) if riders else np.zeros(0, dtype=np.int64)
        self.anchors = np.concatenate(anchors) if anchors else np.zeros(0, dtype=np.int64)

    def __bool__(self) -> bool:
        return bool(len(self.riders))

    def apply(self, pts: np.ndarray, points0: np.ndarray) -> None:
        """Move each rider by its anchor's displacement (in place)."""
        pts[self.riders] = points0[self.riders] + pts[self.anchors] - points0[self.anchors]
