"""Per-vertex lighting on the CPU (no VTK): the colours the viewport draws unlit.

Why: on software GL (Mesa llvmpipe) VTK's per-fragment lighting costs about a third of a frame at the
editor's view size (measured: 35 ms lit vs 22 ms unlit at 1280x759, 20k vertices, loaded machine),
while lighting 20k vertices here takes about a millisecond plus the normals. The model is VTK's own
for one directional headlight (ambient + diffuse + Blinn-Phong specular, two-sided), so the face looks
as it did lit by VTK, with colours interpolated between vertices (Gouraud) instead of per pixel.

The heat map's colours come from a perceptual colour map (viridis: lightness rises monotonically, so
weight reads as brightness, and it stays legible to colour-blind users), through the same shading.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class Material:
    ambient: float = 0.22
    diffuse: float = 0.85
    specular: float = 0.12
    specular_power: float = 20.0
    light: float = 0.85  # the headlight's intensity


class VertexNormals:
    """Area-weighted vertex normals of one triangle mesh, recomputed per frame: coordinates kept as separate
    float32 arrays (gathers of scalars are several times faster than of rows; ``take`` and in-place arithmetic
    save another third) and summed onto the corners with one sparse product per axis.

    A call after another redoes only what moved: the triangles with a corner whose (float32) coordinates
    changed, and the normals of those triangles' corners, each summed over all its triangles as the whole
    computation sums it, so the result is the same to the bit. Why: a slider moves a part of the face (a brow
    500 of the ICT head's 26,719 vertices, open_jaw 7,000), and the normals were a twentieth of its frame.
    ``changed`` says which vertices' normals the last call recomputed (None: all)."""

    #: above this share of the vertices moved, the whole computation costs less than the bookkeeping (measured
    #: on the ICT head: open_jaw moves 27% and its partial path cost 1.4× the whole one; a brow's 2% cost a third)
    PARTIAL_SHARE = 0.1

    def __init__(self, triangles: np.ndarray, n_points: int) -> None:
        tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        self.corners = [np.ascontiguousarray(tri[:, k]) for k in range(3)]
        m = len(tri)
        # vertex x triangle incidence: a triangle's (area-scaled) normal is added to its three corners
        self.incidence = sp.csr_matrix(
            (np.ones(3 * m, np.float32), (tri.T.ravel(), np.tile(np.arange(m), 3))), shape=(int(n_points), m))
        self.changed: np.ndarray | None = None
        self._xyz: np.ndarray | None = None  # (3, N) float32: the coordinates of the last call
        self._faces: np.ndarray | None = None  # (3, M) float32: the triangles' area-scaled normals then
        self._normals: np.ndarray | None = None  # (3, N): the result then

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(3, N) float32 unit normals."""
        xyz = np.ascontiguousarray(np.asarray(points).T, dtype=np.float32)
        last = self._xyz
        if last is None or last.shape != xyz.shape:
            return self._all(xyz)
        moved = xyz[0] != last[0]
        moved |= xyz[1] != last[1]
        moved |= xyz[2] != last[2]
        if np.count_nonzero(moved) > self.PARTIAL_SHARE * len(moved):
            return self._all(xyz)
        mv = np.flatnonzero(moved)
        self._xyz = xyz
        inc = self.incidence
        mark = np.zeros(inc.shape[1], dtype=bool)  # the triangles with a moved corner
        mark[_rows(inc, mv)[0]] = True
        t = np.flatnonzero(mark)
        a, b, c = (k.take(t) for k in self.corners)
        self._faces[:, t] = _face_normals(xyz, a, b, c)
        corner = np.zeros(len(moved), dtype=bool)
        corner[a] = True
        corner[b] = True
        corner[c] = True
        v = np.flatnonzero(corner)
        cols, count = _rows(inc, v)  # their rows of the incidence, in its order: the sums come out the same
        sub = sp.csr_matrix((np.ones(len(cols), np.float32), cols, np.concatenate([[0], np.cumsum(count)])),
                            shape=(len(v), inc.shape[1]))  # fmt: skip
        self._normals[:, v] = _unit(self._sum(sub))
        self.changed = v
        return self._normals.copy()

    def _all(self, xyz: np.ndarray) -> np.ndarray:
        self._xyz, self.changed = xyz, None
        self._faces = _face_normals(xyz, *self.corners)
        self._normals = _unit(self._sum(self.incidence))
        return self._normals.copy()

    def _sum(self, inc: sp.csr_matrix) -> np.ndarray:
        f = self._faces
        return np.stack([inc @ f[0], inc @ f[1], inc @ f[2]])


def _rows(m: sp.csr_matrix, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The column indices of some rows of ``m`` end to end, and each row's count (scipy's row indexing costs
    several times more at a few hundred rows)."""
    start = m.indptr.take(rows)
    count = m.indptr.take(rows + 1) - start
    at = np.repeat(start - np.cumsum(count) + count, count) + np.arange(int(count.sum()))
    return m.indices.take(at), count


def _face_normals(xyz: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(3, len(a)) float32: the triangles' (a, b, c) normals scaled by twice their area."""
    x, y, z = xyz
    ax, ay, az = x.take(a), y.take(a), z.take(a)
    ux, uy, uz = x.take(b), y.take(b), z.take(b)
    vx, vy, vz = x.take(c), y.take(c), z.take(c)
    for u, v, w in ((ux, vx, ax), (uy, vy, ay), (uz, vz, az)):
        u -= w
        v -= w
    return np.stack([uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx])


def _unit(n: np.ndarray) -> np.ndarray:
    """(3, n) scaled to unit length in place (0 stays 0)."""
    length = n[0] * n[0]
    length += n[1] * n[1]
    length += n[2] * n[2]
    np.sqrt(length, out=length)
    n /= np.maximum(length, 1e-12, out=length)
    return n


def shade(base: np.ndarray, normals: np.ndarray, camera_position, focal_point,
          material: Material = Material(), out: np.ndarray | None = None) -> np.ndarray:
    """Colours (N, 3) uint8 of `base` (N, 3) uint8 with (3, N) `normals`, lit by VTK's headlight: directional
    along the view direction, two-sided (a normal facing away is flipped), the viewer taken as far away so the
    specular half-vector is the light direction. `out` is filled in place when given."""
    to_light = np.asarray(camera_position, dtype=np.float64) - np.asarray(focal_point, dtype=np.float64)
    to_light = (to_light / max(float(np.linalg.norm(to_light)), 1e-12)).astype(np.float32)
    d = np.abs(to_light @ normals)
    m = material
    spec = _power(d, m.specular_power)
    spec *= np.float32(255.0 * m.specular * m.light)
    # on the flat (3N,) colours: a (N, 3) * (N, 1) broadcast runs numpy's inner loop once per vertex
    lit = np.asarray(base).reshape(-1) * np.repeat(m.ambient + m.diffuse * m.light * d, 3)
    lit += np.repeat(spec, 3)
    if out is None:
        out = np.empty(base.shape, np.uint8)
    np.clip(lit, 0, 255, out=lit)
    out.reshape(-1)[:] = lit
    return out


def _power(d: np.ndarray, p: float) -> np.ndarray:
    """d ** p, by repeated squaring when p is a small whole number (float32 pow costs ten products)."""
    if p != int(p) or not 0 < p <= 64:
        return d ** np.float32(p)
    out, sq, e = None, d.copy(), int(p)
    while e:
        if e & 1:
            out = sq.copy() if out is None else out * sq
        e >>= 1
        if e:
            sq *= sq
    return out


def viridis_table(n: int = 256) -> np.ndarray:
    """The perceptual colour map as (n, 3) uint8, from pyqtgraph's bundled tables."""
    import pyqtgraph as pg  # noqa: PLC0415 (only the viewport needs it)

    return np.asarray(pg.colormap.get("viridis").getLookupTable(nPts=n, alpha=False), dtype=np.uint8)[:, :3]


def heat_colours(weights: np.ndarray, table: np.ndarray) -> np.ndarray:
    """Weights 0..1 -> colours of `table`."""
    idx = np.clip(np.rint(np.asarray(weights, dtype=float) * (len(table) - 1)), 0, len(table) - 1).astype(np.int64)
    return table[idx]
