"""Reading user meshes for the importer, and the small mesh-graph tools it needs.

Any mesh pyvista reads (polygons are triangulated; a reader's failure is reported as such), CANDIDE-3 .wfm
through `muscles.faces.candide`, and OBJ read here, so that vertex i is the file's i-th ``v`` line: VTK's OBJ reader
splits a vertex wherever texture coordinates or normals differ from face to face, which would renumber the
vertices a feature-point file names.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix

from codec.errors import FbaError


class MeshImportError(FbaError):
    """A user mesh or its feature points cannot make a face; the message names the file and the point."""


@dataclass
class RawMesh:
    path: str
    points: np.ndarray  # (N,3)
    triangles: np.ndarray  # (M,3)
    colors: np.ndarray | None = None  # (N,3) uint8
    feature_points: dict[str, int] = field(default_factory=dict)  # carried by the file (CANDIDE)


def read_mesh(path: "str | os.PathLike[str]") -> RawMesh:
    """Points and triangles of any mesh pyvista reads (polygons are triangulated), or of a CANDIDE-3 .wfm."""
    p = str(path)
    if not Path(p).is_file():
        raise MeshImportError(f"{p}: no such mesh file")
    if p.lower().endswith(".wfm"):
        from muscles.faces.candide import read_wfm  # noqa: PLC0415

        m = read_wfm(p)
        return RawMesh(p, m.shaped(), m.triangles, None, dict(m.feature_points))
    if p.lower().endswith(".obj"):
        return _read_obj(p)
    import pyvista as pv  # noqa: PLC0415

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            data = pv.read(p)
        except Exception as e:  # noqa: BLE001  (VTK readers raise anything; the user needs the file named)
            raise MeshImportError(f"{p}: pyvista cannot read this mesh ({e})") from None
    failed = [w for w in caught if "raised an error while reading" in str(w.message)]
    if failed:
        reader = str(failed[0].message).split("`")[1] if "`" in str(failed[0].message) else "its reader"
        raise MeshImportError(f"{p}: pyvista cannot read this mesh ({reader} failed)")
    if isinstance(data, pv.MultiBlock):
        data = data.combine()
    surf = data.extract_surface(algorithm=None) if not isinstance(data, pv.PolyData) else data
    surf = surf.triangulate()
    faces = np.asarray(surf.faces)
    if surf.n_points == 0 or len(faces) == 0:
        raise MeshImportError(f"{p}: the mesh has no triangles")
    tris = faces.reshape(-1, 4)[:, 1:].astype(np.int64)
    pts = np.asarray(surf.points, dtype=np.float64)
    if not np.isfinite(pts).all():
        raise MeshImportError(f"{p}: the mesh has NaN or infinite coordinates")
    colors = None
    for key in ("RGB", "rgb", "RGBA", "Colors"):
        if key in surf.point_data:
            c = np.asarray(surf.point_data[key])
            if c.ndim == 2 and c.shape[1] >= 3:
                colors = (c[:, :3] * (255 if c.dtype.kind == "f" and c.max() <= 1 else 1)).astype(np.uint8)
                break
    return RawMesh(p, pts, tris, colors)


def _read_obj(path: str) -> RawMesh:
    """OBJ read by us: VTK's reader splits a vertex wherever its texture coordinates or normals differ from
    face to face, which would renumber the vertices a feature-point file names. Here vertex i is the file's
    i-th ``v`` line; polygons are fanned into triangles; ``v x y z r g b`` colours (0..1) are kept.

    A vectorised pass reads well-formed files (every ``v`` line alike, positive indices); anything else goes
    line by line, which also names the line of an error.
    """
    with open(path, encoding="utf-8", errors="replace") as fh:
        text = fh.read()
    fast = _read_obj_fast(path, text)
    return fast if fast is not None else _read_obj_lines(path, text)


def _read_obj_fast(path: str, text: str) -> RawMesh | None:
    lines = text.splitlines()
    v = [ln[2:] for ln in lines if ln.startswith("v ")]
    f = [ln[2:] for ln in lines if ln.startswith("f ")]
    if not v or not f:
        return None
    width = len(v[0].split())
    if width not in (3, 6) or len(f[0].split()) != 3:
        return None
    try:
        vals = np.array(" ".join(v).split(), dtype=np.float64)
        with warnings.catch_warnings():  # a malformed token ends the parse early: caught by the size check
            warnings.simplefilter("ignore", DeprecationWarning)
            idx = np.fromstring(re.sub(r"/\S*", "", " ".join(f)), dtype=np.int64, sep=" ") - 1
    except ValueError:
        return None
    if vals.size != width * len(v) or idx.size != 3 * len(f):
        return None  # lines of different lengths (or polygons): the careful reader sorts them out
    vals = vals.reshape(-1, width)
    idx = idx.reshape(-1, 3)
    if idx.min() < 0 or idx.max() >= len(vals) or not np.isfinite(vals).all():
        return None
    colors = None
    if width == 6:
        c = vals[:, 3:]
        colors = np.clip(np.rint(c * 255 if c.max() <= 1 else c), 0, 255).astype(np.uint8)
    return RawMesh(path, np.ascontiguousarray(vals[:, :3]), idx, colors)


def _read_obj_lines(path: str, text: str) -> RawMesh:
    pts: list[list[float]] = []
    cols: list[list[float]] = []
    tris: list[tuple[int, int, int]] = []
    for n, line in enumerate(text.splitlines(), start=1):
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "v":
            try:
                vals = [float(t) for t in tok[1:7]]
            except ValueError:
                raise MeshImportError(f"{path}:{n}: expected 'v x y z', got {line.strip()!r}") from None
            if len(vals) < 3:
                raise MeshImportError(f"{path}:{n}: expected 'v x y z', got {line.strip()!r}")
            pts.append(vals[:3])
            if len(vals) == 6:
                cols.append(vals[3:])
        elif tok[0] == "f":
            idx = []
            for t in tok[1:]:
                try:
                    i = int(t.split("/")[0])
                except ValueError:
                    raise MeshImportError(f"{path}:{n}: bad face corner {t!r}") from None
                i = i - 1 if i > 0 else len(pts) + i  # 1-based, or relative when negative
                if not 0 <= i < len(pts):
                    raise MeshImportError(f"{path}:{n}: face corner {t!r} names no vertex defined so far")
                idx.append(i)
            if len(idx) < 3:
                raise MeshImportError(f"{path}:{n}: a face needs 3 corners, got {len(idx)}")
            tris.extend((idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1))
    if not pts or not tris:
        raise MeshImportError(f"{path}: the mesh has no triangles")
    points = np.array(pts, dtype=np.float64)
    if not np.isfinite(points).all():
        raise MeshImportError(f"{path}: the mesh has NaN or infinite coordinates")
    colors = None
    if len(cols) == len(pts):
        c = np.array(cols)
        colors = np.clip(np.rint(c * 255 if c.max() <= 1 else c), 0, 255).astype(np.uint8)
    return RawMesh(path, points, np.array(tris, dtype=np.int64), colors)


# ------------------------------------------------------------------ mesh-graph tools (numpy + scipy.sparse)
def unit_vector(v: np.ndarray) -> np.ndarray:
    """v / |v|, or v itself when it is zero."""
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else v


def edges(tris: np.ndarray, n: int) -> np.ndarray:
    """Unique undirected edges (E, 2) of a triangle list, smaller id first."""
    e = np.sort(np.vstack([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1).astype(np.int64)
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.c_[key // n, key % n]


def nudged(points: np.ndarray, tris: np.ndarray, t: float = 0.2) -> np.ndarray:
    """Each vertex moved a fraction ``t`` towards the mean of its edge neighbours (isolated vertices stay)."""
    n = len(points)
    e = edges(tris, n)
    a = coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
    deg = np.asarray(a.sum(axis=1)).ravel()
    mean = (a @ points) / np.maximum(deg, 1)[:, None]
    return np.where(deg[:, None] > 0, points + t * (mean - points), points)


def component_labels(n: int, tris: np.ndarray) -> np.ndarray:
    """Connected piece of each vertex (a label per vertex, 0..pieces-1)."""
    from scipy.sparse.csgraph import connected_components  # noqa: PLC0415

    e = np.vstack([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def path_length(points: np.ndarray, tris: np.ndarray, a: int, b: int, limit: float = np.inf) -> float:
    """Shortest distance over the mesh edges from a to b (inf beyond ``limit``)."""
    from scipy.sparse.csgraph import dijkstra  # noqa: PLC0415

    n = len(points)
    e = edges(tris, n)
    w = np.linalg.norm(points[e[:, 0]] - points[e[:, 1]], axis=1)
    g = coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
    d = dijkstra(g, indices=a, limit=limit)
    return float(d[b])
