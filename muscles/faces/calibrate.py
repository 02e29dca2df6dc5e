"""FDP calibration: warp a face so that its feature points land on a particular face's feature points.

This is what the standard's FDP feature-point coordinates do to a decoder's generic face. The warp is a
thin-plate RBF through the listed points (`calibrate_warp.RbfWarp`); unlisted points, and every vertex,
follow smoothly. The eyes move as rigid bodies (translated and uniformly scaled, never sheared), because
eyeball FAPs rotate them about their pivots and they must stay spheres. The FAPU, muscle control points and
ellipses then come from the warped face's feature points when the rig is rebuilt (`muscles.rig_build.build_rig`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from codec.fapu import Fapu, FapuError
from muscles.faces.featurefile import FeaturePoints
from muscles.faces.mesh import FaceMesh
from muscles.faces.warp import CalibrationError, RbfWarp

#: Rigid bodies kept undistorted: groups, the pivot they turn about, the feature point at the pupil.
RIGID_EYES: tuple[tuple[tuple[str, ...], str, str], ...] = (
    (("eyeball_l", "iris_l", "pupil_l"), "eye_l", "3.5"),
    (("eyeball_r", "iris_r", "pupil_r"), "eye_r", "3.6"),
)


@dataclass
class CalibrationReport:
    """What the calibration did, for the command line and for tests."""

    targets: dict[str, float] = field(default_factory=dict)  # fp id -> distance moved (mm)
    ignored: dict[str, str] = field(default_factory=dict)  # fp id -> why it was not used
    max_vertex_move: float = 0.0
    eye_scale: dict[str, float] = field(default_factory=dict)
    merged: dict[str, float] = field(default_factory=dict)  # "2.2 and 2.3" -> how far apart their targets were

    def lines(self) -> list[str]:
        out = [f"calibrated to {len(self.targets)} feature points; largest vertex move {self.max_vertex_move:.3f} mm"]
        if self.targets:
            far = sorted(self.targets.items(), key=lambda kv: -kv[1])[:5]
            out.append("largest feature-point moves: " + ", ".join(f"{k} {v:.3f} mm" for k, v in far))
        for name, s in self.eye_scale.items():
            out.append(f"{name}: rigid, uniform scale {s:.4f}")
        for names, spread in self.merged.items():
            out.append(f"{names} are one place on this face; their targets ({spread:.3f} mm apart) steer the warp "
                       "by their mean")
        for k, why in self.ignored.items():
            out.append(f"ignored {k}: {why}")
        return out


def _coords(targets: "FeaturePoints | Mapping[str, np.ndarray]") -> tuple[dict[str, np.ndarray], FeaturePoints | None]:
    if isinstance(targets, FeaturePoints):
        if targets.vertices:
            k = sorted(targets.vertices)[0]
            raise CalibrationError(
                f"{targets.where(k)}: point {k} names a vertex; calibration targets must be coordinates "
                "(vertex ids belong with an imported mesh: fba face import)"
            )
        return dict(targets.coords), targets
    return {k: np.asarray(v, dtype=float).reshape(3) for k, v in targets.items()}, None


def _merge_shared(src: np.ndarray, dst: np.ndarray, ids: list[str], report: CalibrationReport
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Feature points at one place on the face (the closed lips' 2.2 and 2.3) steer the warp by their mean target.

    A face may put two FDP points at one spot (lips in contact, a nose bump on the tip); a real face's
    targets for them may still differ a little. The warp cannot send one place to two, so it takes the mean
    and the report says so.
    """
    dst = dst.copy()
    key = [tuple(np.round(p, 9)) for p in src]
    by_place: dict[tuple, list[int]] = {}
    for i, k in enumerate(key):
        by_place.setdefault(k, []).append(i)
    for members in by_place.values():
        if len(members) > 1:
            spread = max(float(np.linalg.norm(dst[i] - dst[members[0]])) for i in members)
            if spread > 0:
                mean = dst[members].mean(axis=0)
                dst[members] = mean
                names = " and ".join(ids[i] for i in members)
                report.merged[names] = spread
    return src, dst


def calibrate_face(
    face: FaceMesh, targets: "FeaturePoints | Mapping[str, np.ndarray]", name: str | None = None
) -> tuple[FaceMesh, CalibrationReport]:
    """A new FaceMesh whose listed feature points are exactly at ``targets``; the rest follows the warp.

    Targets equal to the face's own feature points give back the same geometry (bit for bit).
    """
    coords, source = _coords(targets)
    report = CalibrationReport()
    src, dst, ids = [], [], []
    for fp_id, xyz in coords.items():
        try:
            p = face.fp_position(fp_id)
        except KeyError as e:
            where = source.where(fp_id) if source else fp_id
            report.ignored[fp_id] = f"{where}: {e.args[0]}"
            continue
        src.append(p)
        dst.append(xyz)
        ids.append(fp_id)
        report.targets[fp_id] = float(np.linalg.norm(xyz - p))
    if not ids:
        raise CalibrationError("none of the target feature points exists on the face")
    warp = RbfWarp(*_merge_shared(np.array(src), np.array(dst), ids, report), ids)

    points = warp(face.points)
    pivots = {k: warp(v)[0] for k, v in face.pivots.items()}
    virtual = {k: warp(v)[0] for k, v in face.virtual_points.items()}

    if not warp.is_identity:
        for groups, pivot, pupil in RIGID_EYES:
            members = np.unique(np.concatenate([face.groups.get(g, np.empty(0, np.int64)) for g in groups]))
            if pivot not in face.pivots:
                continue
            # anchor: the pupil if it is on the eye, else the pivot; scale from the warp's local volume change
            on_eye = pupil in face.feature_points and face.feature_points[pupil] in set(members.tolist())
            anchor_src = face.fp_position(pupil) if on_eye else face.pivots[pivot]
            anchor_dst = warp(anchor_src)[0]
            det = float(np.linalg.det(warp.jacobian(face.pivots[pivot])))
            if det <= 0:
                raise CalibrationError(f"the warp folds the face over near pivot {pivot}: the targets cross each other")
            s = det ** (1.0 / 3.0)
            report.eye_scale[pivot] = s
            if len(members):
                points[members] = anchor_dst + s * (face.points[members] - anchor_src)
            pivots[pivot] = anchor_dst + s * (face.pivots[pivot] - anchor_src)

    # listed feature points exactly at their targets (the warp reaches them only to ~1e-9); two ids on one
    # vertex get the mean of their targets
    on_vertex: dict[int, list[np.ndarray]] = {}
    for fp_id, xyz in zip(ids, dst, strict=True):
        if fp_id in face.feature_points:
            on_vertex.setdefault(face.feature_points[fp_id], []).append(np.asarray(xyz, dtype=float))
        else:
            virtual[fp_id] = np.array(xyz, dtype=float)
    for vid, xyzs in on_vertex.items():
        points[vid] = xyzs[0] if len(xyzs) == 1 else np.mean(xyzs, axis=0)
    report.max_vertex_move = float(np.linalg.norm(points - face.points, axis=1).max()) if len(points) else 0.0
    new_positions = {k: points[v] for k, v in face.feature_points.items()} | virtual
    try:
        Fapu.from_feature_points(new_positions)
    except FapuError as e:
        where = source.path if source is not None else "the targets"
        raise CalibrationError(f"{where}: the calibrated face would have no usable FAPU: {e}") from None
    out = replace(
        face,
        points=points,
        virtual_points=virtual,
        pivots=pivots,
        groups={k: v.copy() for k, v in face.groups.items()},
        feature_points=dict(face.feature_points),
        missing=dict(face.missing),
        name=name or f"{face.name}-calibrated",
    )
    return out, report
