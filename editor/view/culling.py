"""Which triangles the viewport draws, and whether it may cull the faces turned away from the viewer.

Why: on software GL (Mesa llvmpipe) rasterising the face is most of a frame — the ICT-FaceKit head's 51k
triangles cost about two thirds of a slider-to-frame step — and about half of them face away from the
viewer at any moment (the back of the head, the far sides of the teeth, gums and eyeballs, the mouth's
lining seen from outside). Culling them changes nothing on screen only where

* the mesh is wound consistently (each edge crossed once each way) and outwards, so that the side of a
  surface one sees is its front, and
* one cannot look into the head: its skin (the largest connected part) is open only below the chin (the
  neck's cut, seen only from underneath), its mouth and eyes closed off behind by a socket joined to the
  lips and lids (both faces that come with FBA Studio are). A head whose lips or lids end in a free edge
  (an imported mesh with a separate mouth interior or eyeballs in open lids) shows the inside of its skull
  through any gap there, and is drawn whole.

Open cards — eyelashes: strips seen from either side — are drawn twice, the second time reversed, so they
stay visible from behind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

#: a connected part whose open (boundary) edges are at least this share of its edges is a card, seen from
#: both sides (the kit's lash strips: 16%; a head open at the neck: 0.1%; a mouth socket open at the lips: 2%)
CARD_BOUNDARY = 0.10


@dataclass(frozen=True)
class DrawPlan:
    triangles: np.ndarray  # what the viewport draws: the face's triangles, cards twice
    cull: bool  # back faces may be culled


def draw_plan(triangles: np.ndarray, points: np.ndarray, chin: "np.ndarray | None" = None) -> DrawPlan:
    """The triangles to draw for a face and whether back-face culling is exact for it; ``chin``: the chin's
    point (feature point 2.1), below which the skin may be open. Without it nothing is culled."""
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    points = np.asarray(points, dtype=np.float64)
    whole = DrawPlan(tri, False)
    if not len(tri) or chin is None:
        return whole
    n = max(int(tri.max()) + 1, len(points))
    directed = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    code = directed[:, 0] * n + directed[:, 1]
    if len(np.unique(code)) < len(code) or not _faces_outwards(tri, points):
        return whole  # an edge crossed twice the same way: the winding says nothing of which side is seen
    open_edge = ~np.isin(code, directed[:, 1] * n + directed[:, 0])  # no triangle crosses it the other way
    graph = sp.coo_matrix((np.ones(len(directed)), (directed[:, 0], directed[:, 1])), shape=(n, n))
    _, part = connected_components(graph, directed=False)
    edge_part = part[directed[:, 0]]
    skin = np.argmax(np.bincount(part[tri[:, 0]]))
    if (points[directed[open_edge & (edge_part == skin)].ravel(), 1] >= chin[1]).any():
        return whole  # an opening in the face itself: the inside of the head shows through its gaps
    # a part's undirected edges: its inner ones are listed twice (once each way), its open ones once
    opened = np.bincount(edge_part[open_edge], minlength=part.max() + 1)
    edges = (np.bincount(edge_part, minlength=part.max() + 1) + opened) / 2
    card = (opened >= CARD_BOUNDARY * np.maximum(edges, 1))[part[tri[:, 0]]]
    return DrawPlan(np.concatenate([tri, tri[card][:, ::-1]]), True)


def _faces_outwards(tri: np.ndarray, points: np.ndarray) -> bool:
    """The area-weighted normals of the mesh point away from its centroid (a head, a mask seen from the front)
    more than towards it."""
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    normal = np.cross(b - a, c - a)
    centre = (a + b + c) / 3
    return float(np.einsum("ij,ij->", normal, centre - points[np.unique(tri)].mean(axis=0))) > 0
