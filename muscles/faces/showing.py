"""How much of each eyeball a viewer in front of the face sees (mm²): none may show through closed lids.

Every drawn triangle near the eye is z-buffered in a fine orthographic view along the line from the eye to the
renderer's camera (`muscles.render.camera_for`, the front view of stills and of the editor's home view), and the
pixels whose nearest triangle is the eyeball's are counted. Lashes and skin cover it alike; the eyes' wet shells
are not drawn (the ICT head's), so they do not. Vertices alone do not do: the ICT head's closed upper lid left a
wedge of sclera 0.5 mm across at the inner corner between two lid vertices and the lashes, which a check of
which eyeball vertices are covered passed.
"""

from __future__ import annotations

import math

import numpy as np

from muscles.model import kernel

#: The view's pixel (mm): a sliver a tenth of a millimetre wide is five pixels across.
PIXEL = 0.02
#: Triangles with a vertex within this many eye radii of the pivot are drawn in an eye's view.
REACH = 2.0


def eyeball_showing(deformer, pts: np.ndarray, pixel: float = PIXEL) -> dict[str, float]:
    """{eye key: mm² of its eyeball a viewer in front sees} for the posed vertices ``pts`` (N, 3)."""
    from muscles.render import DEFAULT_SIZE, camera_for  # noqa: PLC0415  (pure numpy; the module's VTK is lazy)

    face, rig = deformer.face, deformer.rig
    tris = np.asarray(face.triangles, dtype=np.int64)
    camera, _, _ = camera_for(face, DEFAULT_SIZE[0] / DEFAULT_SIZE[1])
    out: dict[str, float] = {}
    for key, eye in rig.eyes.items():
        ball = np.zeros(len(pts), dtype=bool)
        for g in eye.groups:
            ball[rig.groups[g]] = True
        if not ball.any():
            continue
        centre = pts[ball].mean(axis=0)
        radius = float(np.linalg.norm(pts[ball] - centre, axis=1).max())
        near = (np.linalg.norm(pts - centre, axis=1) < REACH * radius)[tris].any(axis=1)
        t = tris[near]
        view = camera - centre
        view /= np.linalg.norm(view)
        across = np.cross([0.0, 1.0, 0.0], view)
        across /= np.linalg.norm(across)
        frame = np.stack([across, np.cross(view, across), view])  # x, y on the screen, z towards the viewer
        q = (pts - centre) @ frame.T
        lo = q[ball, :2].min(axis=0) - pixel
        size = np.ceil((q[ball, :2].max(axis=0) + pixel - lo) / pixel).astype(np.int64)
        seen = _front(q[:, 0] - lo[0], q[:, 1] - lo[1], q[:, 2], t, ball[t].any(axis=1), pixel, size[0], size[1])
        out[key] = float(seen) * pixel * pixel
    return out


@kernel
def _front(x, y, depth, tris, is_ball, pixel, nx, ny) -> int:
    """The pixels (of ``nx`` × ``ny``, ``pixel`` wide, from 0, 0) whose nearest triangle (largest ``depth``) is
    one of ``is_ball``: a z-buffer, compiled (numba) for the few thousand triangles of an eye."""
    zbuf = np.full((ny, nx), -np.inf)
    ball = np.zeros((ny, nx), dtype=np.bool_)
    for k in range(len(tris)):
        a, b, c = tris[k, 0], tris[k, 1], tris[k, 2]
        ax, ay, bx, by, cx, cy = x[a] / pixel, y[a] / pixel, x[b] / pixel, y[b] / pixel, x[c] / pixel, y[c] / pixel
        den = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
        if abs(den) < 1e-12:
            continue
        i0, i1 = max(int(math.floor(min(ax, bx, cx))), 0), min(int(math.ceil(max(ax, bx, cx))), nx - 1)
        j0, j1 = max(int(math.floor(min(ay, by, cy))), 0), min(int(math.ceil(max(ay, by, cy))), ny - 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                px, py = i + 0.5, j + 0.5
                u = ((px - ax) * (cy - ay) - (cx - ax) * (py - ay)) / den
                v = ((bx - ax) * (py - ay) - (px - ax) * (by - ay)) / den
                if u < 0.0 or v < 0.0 or u + v > 1.0:
                    continue
                z = depth[a] + u * (depth[b] - depth[a]) + v * (depth[c] - depth[a])
                if z > zbuf[j, i]:
                    zbuf[j, i] = z
                    ball[j, i] = is_ball[k]
    return int(ball.sum())
