"""Dragging a feature point in the 3-D view sets the FAPs that move it.

The FAPs of a feature point (the standard's table: open_jaw, thrust_jaw and shift_jaw move 2.1) are
solved by least squares through the FAP -> point map, linearised at the current pose and refined by a
few Gauss-Newton steps (the map is not linear: the jaw turns about its hinge). The target is the
pointer on the plane through the point facing the camera: the motion in that plane is matched, and the
depth is held where the point's FAPs can hold it (with a lower weight, DEPTH_WEIGHT: opening the jaw
swings the chin back, thrust_jaw brings it forward). Each FAP stays within its range; with link L/R a
FAP and its twin move together, as the panel's mirror does. One drag is one undo step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from codec.faps import FAPS, twin
from editor.panels.fap_filter import faps_of_feature_point
from editor.pose import PoseState, clamp_range, mirror_sign

#: FAP units per finite-difference step (about 1 mm for a typical FAPU) and the steps per solve
STEP = 30.0
ITERATIONS = 3
#: a small pull towards the pose at the drag's start, so FAPs that do not help stay put (mm^2 per unit^2)
DAMPING = 1e-8
#: how much holding the point's depth counts against following the pointer in the view plane
DEPTH_WEIGHT = 0.5
#: the pointer must press within this many pixels of a feature point's marker to drag it
GRAB_PIXELS = 10


def solve_point(deform: Callable[[np.ndarray], np.ndarray], resolved: np.ndarray, values: np.ndarray,
                vertex: int, faps: list[int], delta: np.ndarray, plane: np.ndarray,
                mirror: bool = False) -> dict[int, int]:
    """New values (FAP number -> value) of `faps` so that `vertex` moves by `delta` (3,) mm, measured in the
    view `plane` (2, 3: the camera's right and up; the depth along their normal counts DEPTH_WEIGHT), from
    the pose whose resolved 68-vector is `resolved` and whose own low-level values are `values` (the
    bounds apply to these); each within the FAP's range."""
    plane = np.asarray(plane, dtype=np.float64)
    normal = np.cross(plane[0], plane[1])
    plane = np.vstack([plane, DEPTH_WEIGHT * normal / np.linalg.norm(normal)])
    resolved = np.asarray(resolved, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    p0 = deform(resolved)[vertex]
    target = plane @ (p0 + np.asarray(delta, dtype=np.float64))
    lo = np.array([FAPS[n - 1].accepted_range[0] for n in faps], dtype=np.float64) - values[[n - 1 for n in faps]]
    hi = np.array([FAPS[n - 1].accepted_range[1] for n in faps], dtype=np.float64) - values[[n - 1 for n in faps]]
    x = np.zeros(len(faps))

    def moved(step: np.ndarray) -> np.ndarray:
        v = resolved.copy()
        for n, s in zip(faps, step, strict=True):
            v[n - 1] += s
            if mirror and twin(n) is not None and twin(n) not in faps:
                v[twin(n) - 1] += mirror_sign(n) * s
        return v

    from scipy.optimize import lsq_linear  # noqa: PLC0415 (scipy.optimize costs start-up time; drags are rare)

    for _ in range(ITERATIONS):
        base = deform(moved(x))[vertex]
        jac = np.empty((3, len(faps)))
        for k in range(len(faps)):
            e = np.zeros(len(faps))
            e[k] = STEP
            jac[:, k] = plane @ (deform(moved(x + e))[vertex] - base) / STEP
        r = target - plane @ base
        a = np.vstack([jac, np.sqrt(DAMPING) * np.eye(len(faps))])
        b = np.concatenate([r, np.zeros(len(faps))])
        step = lsq_linear(a, b, bounds=(lo - x - 1e-9, hi - x + 1e-9)).x
        x = np.clip(x + step, lo, hi)
        if np.abs(step).max() < 0.5:
            break
    return {n: int(round(values[n - 1] + s)) for n, s in zip(faps, x, strict=True)}


def pose_with(state: PoseState, new: dict[int, int], mirror: bool) -> PoseState:
    """The pose with the solved FAP values (and, with the L/R link, their twins mirrored)."""
    values = list(state.values)
    for n, v in new.items():
        values[n - 1] = int(v)
        if mirror and twin(n) is not None and twin(n) not in new:
            values[twin(n) - 1] = clamp_range(twin(n), mirror_sign(n) * int(v))
    return PoseState(tuple(values), state.viseme, state.expression)


class PointDrag:
    """A left drag that starts on a feature point's marker moves the point (the window's view handler):
    the markers of every point when the feature points are shown, else the selected point's."""

    def __init__(self, window) -> None:  # the MainWindow
        self.window = window
        self.fp: str | None = None
        self.key = ""
        self._start: dict | None = None

    def draggable(self) -> list[str]:
        w = self.window
        if w.overlays.visible["feature_points"]:
            ids = list(w.face.feature_points)
        else:
            ids = [w.selected_fp] if w.selected_fp else []
        return [i for i in ids if i in w.face.feature_points and faps_of_feature_point(i)]

    def point_at(self, x: int, y: int) -> str | None:
        """The draggable feature point whose marker is under display position (x, y), if any."""
        w = self.window
        ids = self.draggable()
        if not ids:
            return None
        pts = w.viewport.points[[w.face.feature_points[i] for i in ids]]
        screen = w.viewport.world_to_display(pts)
        d = np.hypot(screen[:, 0] - x, screen[:, 1] - y)
        j = int(np.argmin(d))
        return ids[j] if d[j] <= GRAB_PIXELS else None

    def begin(self, x: int, y: int) -> bool:
        w = self.window
        fp = self.point_at(x, y)
        if fp is None:
            return False
        if fp != w.selected_fp:
            w.select_feature_point(fp)
        state = w.pose.state()
        vertex = w.face.feature_points[fp]
        self.fp, self.key = fp, f"point:{fp}"
        point = w.viewport.points[vertex].copy()
        # the point moves as the pointer moves from where it pressed (which is a few pixels off the marker)
        grab = w.viewport.display_to_world(x, y, point)
        self._start = {"state": state, "resolved": w.scene.resolve(state), "vertex": vertex,
                       "point": point, "grab": grab, "plane": w.viewport.view_plane()}
        w.drags.start(self.key)
        return True

    def move(self, x: int, y: int) -> None:
        w, s = self.window, self._start
        if s is None:
            return
        delta = w.viewport.display_to_world(x, y, s["point"]) - s["grab"]
        state = s["state"]
        new = solve_point(w.scene.deform, s["resolved"], np.asarray(state.values), s["vertex"],
                          faps_of_feature_point(self.fp), delta, s["plane"], mirror=w.pose.mirror)
        w.push_pose(pose_with(state, new, w.pose.mirror), f"drag feature point {self.fp}", self.key)

    def end(self) -> None:
        self.window.drags.stop(self.key)
        self._start = None
