"""Riders: vertex groups that move as the skin they grow from (`Rig.attached`: the ICT head's lashes on its lids).

Hair cards are thin sheets; bent by the muscles' smooth weights they crumple. A rider vertex instead copies the
motion of the anchor vertices nearest it at rest among the anchors at the seam (those within `SEAM` mm of
the riders' closest approach), so a lash's root and its tip both go with the lid margin. Where riders lie on skin
vertices (the lashes' roots) they follow those instead, and a root moves exactly as its vertex.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

#: mm: anchor vertices this much farther from the riders than the nearest one still count as the seam
SEAM = 1.0
#: Each rider follows this many seam anchors near it, weighted by inverse square distance (a smooth motion
#: along the seam, so a card spanning a lid corner is not torn between a moving and a still vertex)
NEIGHBOURS = 6


#: mm: a rider vertex this close to a skin vertex is a root: it moves exactly as that vertex, and the riders
#: follow their roots (not the seam)
ROOT = 1e-6


def _roots(rig, points0: np.ndarray, r_ids: np.ndarray) -> np.ndarray:
    """The skin vertices that rider vertices lie on (where the riders grow from: the ICT head's lash cards start
    on vertices of the lid margin), or none. Following the seam's lid-group vertices instead, the lashes beside
    the inner corner, whose margin the lid group leaves out, moved 2.4 mm further than their skin at close_t
    1080 and hung below the margin, showing the eyeball between them."""
    skin = np.asarray(rig.groups.get("skin", ()), dtype=np.int64)
    if not len(skin):
        return skin
    d, j = cKDTree(points0[skin]).query(points0[r_ids])
    return np.unique(skin[j[d <= ROOT]])


class Riders:
    """Rider and anchor vertex ids of a rig's ``attached`` groups; `apply` moves the riders."""

    def __init__(self, rig, points0: np.ndarray) -> None:
        riders, anchors = [], []
        for rider, anchor in rig.attached.items():
            r_ids = rig.groups[rider]
            a_ids = np.setdiff1d(rig.groups[anchor], r_ids)
            if not (len(r_ids) and len(a_ids)):
                continue
            roots = _roots(rig, points0, r_ids)
            if len(roots):  # the skin the riders grow from, whatever its group
                a_ids = roots
            else:
                gap = cKDTree(points0[r_ids]).query(points0[a_ids])[0]
                a_ids = a_ids[gap <= gap.min() + SEAM]
            k = min(NEIGHBOURS, len(a_ids))
            d, j = cKDTree(points0[a_ids]).query(points0[r_ids], k=k)
            d, j = d.reshape(len(r_ids), k), j.reshape(len(r_ids), k)
            w = 1.0 / (d + 0.5) ** 2
            w[d[:, 0] <= ROOT, 1:] = 0.0  # a root moves exactly as the skin vertex it lies on
            riders.append(r_ids)
            anchors.append((a_ids[j], w / w.sum(axis=1, keepdims=True)))
        self.riders = np.concatenate(riders) if riders else np.zeros(0, dtype=np.int64)
        self.anchors = np.concatenate([a for a, _ in anchors]) if anchors else np.zeros((0, 1), dtype=np.int64)
        self.weights = np.concatenate([w for _, w in anchors]) if anchors else np.zeros((0, 1))
        # per frame: the few distinct anchors' displacements, spread by one sparse product over the flat
        # coordinates (x, y, z of a rider from the same coordinate of its anchors: one vector, not three)
        self._seam, inv = np.unique(self.anchors, return_inverse=True)
        rows = np.repeat(np.arange(len(self.riders)), self.anchors.shape[1])
        spread = sp.csr_matrix((self.weights.ravel(), (rows, inv.ravel())), shape=(len(self.riders), len(self._seam)))
        self._spread = sp.kron(spread, sp.eye(3), format="csr")
        self._seam_at = (3 * self._seam[:, None] + np.arange(3)).ravel()
        self._rest, self._seam0 = points0[self.riders].ravel(), points0[self._seam].ravel()
        self._where = (3 * self.riders[:, None] + np.arange(3)).ravel()  # the riders' places in the flat points
        ends = (3 * int(self.riders[0]), 3 * int(self.riders[-1]) + 3) if len(self.riders) else (0, 0)
        self._run = slice(*ends) if np.array_equal(self._where, np.arange(*ends)) else None  # (the ICT lashes')

    def __bool__(self) -> bool:
        return bool(len(self.riders))

    def apply(self, pts: np.ndarray) -> None:
        """Move each rider by its anchors' weighted displacement from the rest (in place). By ``take`` and a 1-D
        index into the flat points: row indexing (and ``np.put``) cost several times more, and the frame's budget
        is a millisecond."""
        if not pts.flags.c_contiguous:
            pts[self.riders] = self._moved(pts.reshape(-1)).reshape(-1, 3)
            return
        flat = pts.reshape(-1)
        moved = self._moved(flat)
        if self._run is not None:
            flat[self._run] = moved
        else:
            flat[self._where] = moved

    def _moved(self, flat: np.ndarray) -> np.ndarray:
        """The riders' new coordinates, flat (x, y, z per rider), from the flat points ``flat``."""
        seam = flat[self._seam_at]
        seam -= self._seam0
        moved = self._spread @ seam
        moved += self._rest
        return moved
