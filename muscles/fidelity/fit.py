"""Fit the low-level FAPs to a target shape: which values make the rig's deformation closest to it over the skin.

The deformation is ``neutral + M @ fap`` plus a few non-linear corrections (eyelids kept on the eyeball, eye
and head rotations). The fit solves the bounded linear least-squares problem on the skin rows of ``M`` first
(through the normal equations: a problem with one row per FAP, so a tuner can refit in milliseconds), then,
where the corrections touch the skin, refines the values on the full deformation (`scipy.optimize.least_squares`).
Eye and head rotations are not fitted: they move no skin (the eyes) or no expression shape (the head).
The fitted pose holds together (`Defects.fold_free`: no skin triangle folded, no lid in the eye): the closest
pose is often a torn one (ICT-FaceKit's jawOpen opens past open_jaw's range, and its unguarded fit lowered
the lower lip below the teeth, folding 67 triangles), so the FAP whose pull-back most unfolds the pose is
held back, the others refitted, until it holds (`Fitter.hold_together`); then each held FAP is let out again
as far as the pose still holds (`Fitter._release`: a pull-back is a coarse step). That can take seconds (about
10 s for ICT-FaceKit's jawOpen): ``fit(progress=…)`` reports each step (`FitProgress`), and a callback that
raises stops the fit.
Each FAP is fitted by its own motion (``deform(..., couple=False)``): the lip corners' zero-fill
(`muscles.resolve.couple_lips`) only acts on a FAP that is exactly zero, which a fitted corner never is.

Residuals: ``rms_mm`` over the skin vertices the target moves (more than `MOVED_MM`), and ``relative`` =
‖fit − target‖ / ‖target − neutral‖ over the whole skin (0: perfect, 1: no better than the neutral face).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.optimize import least_squares, lsq_linear
from threadpoolctl import threadpool_limits

from codec.errors import FbaError
from codec.faps import FAPS, N_FAPS, twin
from muscles.deform import EYE_ROTATION_FAPS, HEAD_FAPS
from muscles.faces.check import FaceChecker
from muscles.surface import skin_mask  # noqa: F401  (the skin a fit is measured on; one rule, in surface)

#: A skin vertex counts as moved by the target when it is displaced by more than this (mm).
MOVED_MM = 0.01
#: Tikhonov weight on the column-normalised FAPs: only enough to keep near-collinear columns from trading
#: large opposite values for a negligible gain (the fit of an exact target stays within 1e-3 relative).
RIDGE = 1e-5
#: Unfolding a fitted pose: each round holds the culprit FAP to this share of its value, at most this many
#: rounds; then the whole pose is scaled towards the neutral face until it holds.
PULL_BACK, MAX_ROUNDS = 0.8, 40
#: The culprit is judged on the triangles whose normal turned further than this cosine (~60°).
NEAR_FOLD = 0.5
#: The refinement's least squares runs on this many BLAS threads: its products are small and many, and OpenBLAS's
#: threads, spinning for each other, made ICT-FaceKit's jawOpen fit take 172 s instead of 19 s on two cores with
#: another process busy (same residual).
REFINE_BLAS_THREADS = 1
#: A culprit's twin on the other side is held back with it when its value is at least this share of the culprit's.
TWIN_SHARE = 0.5


class FitError(FbaError):
    """A target that cannot be fitted: the message names the file (and line) or says what is wrong."""


def read_obj_vertices(path: "str | os.PathLike[str]") -> np.ndarray:
    """The ``v`` lines of an OBJ file in file order, (N, 3) float64.

    Never a mesh reader that builds one point per face corner (VTK's, so ``pyvista.read``): it splits the
    vertices at UV seams and breaks the vertex correspondence with the face.
    """
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as e:
        raise FitError(f"{p}: cannot read ({e.strerror or e})") from None
    out: list[tuple[float, float, float]] = []
    for no, line in enumerate(lines, 1):
        if not line.startswith("v ") and not line.startswith("v\t"):
            continue
        parts = line.split()
        try:
            out.append((float(parts[1]), float(parts[2]), float(parts[3])))
        except (IndexError, ValueError):
            raise FitError(f"{p}:{no}: a vertex line needs three numbers, got {line.strip()[:60]!r}") from None
    if not out:
        raise FitError(f"{p}: no vertex ('v') lines")
    return np.array(out, dtype=np.float64)


def align_to_face(points: np.ndarray, neutral: np.ndarray) -> tuple[np.ndarray, float]:
    """The target in the face's units and place: (points, scale applied).

    A shape exported by another tool may be in cm (the ICT kit) or offset; the scale is the power of ten that
    brings its size nearest the face's, the offset the median per axis of the difference (most vertices of an
    expression shape do not move, so the median is theirs). Rotation is left alone: it is the head's motion.
    """
    spread_t = float(np.sqrt(((points - points.mean(axis=0)) ** 2).sum(axis=1).mean()))
    spread_f = float(np.sqrt(((neutral - neutral.mean(axis=0)) ** 2).sum(axis=1).mean()))
    scale = 1.0
    if spread_t > 0 and spread_f > 0:
        scale = float(10.0 ** np.round(np.log10(spread_f / spread_t)))
    scaled = points * scale
    offset = np.median(neutral - scaled, axis=0)
    return scaled + offset, scale


def load_target(path: "str | os.PathLike[str]", face) -> np.ndarray:
    """A target shape for ``face``: its OBJ vertices, checked for count, aligned to the face (`align_to_face`)."""
    pts = read_obj_vertices(path)
    if len(pts) != face.n_vertices:
        raise FitError(f"{path}: {len(pts)} vertices, but face {face.name!r} has {face.n_vertices} "
                       "(a target must have the face's vertices in the face's order)")  # fmt: skip
    return align_to_face(pts, np.asarray(face.points, dtype=np.float64))[0]


@dataclass
class FitResult:
    faps: np.ndarray  # (68,) FAPU
    points: np.ndarray  # (N, 3) the fitted deformation
    rms_mm: float
    relative: float
    error: np.ndarray = field(repr=False)  # (N,) mm, |fit − target| per vertex (0 off the skin)
    moved: np.ndarray = field(repr=False)  # (N,) bool: skin vertices the target moves
    held: list[str] = field(default_factory=list)  # FAPs held back so that the pose does not fold
    #: {FAP number: (lowest, highest) FAPU} where the fit held a FAP back: a tuner's linear fits keep to them
    limits: dict[int, tuple[float, float]] = field(default_factory=dict)

    def named(self) -> dict[str, float]:
        """The FAPs as {name: value}, rounded to 0.01 FAPU (what `fba pose --fap` reads); zeros left out."""
        out = {FAPS[i].name: round(float(v), 2) for i, v in enumerate(self.faps) if i >= 2}
        return {k: v for k, v in out.items() if v != 0.0}


@dataclass(frozen=True)
class FitProgress:
    """Where a fit is, for a progress display: ``str()`` reads as its status lines (why: a fit that unfolds runs
    for seconds, and a user waiting wants to see that it moves and what it holds back)."""

    stage: str  # "fitting", "refining", "unfolding", "trying" (a FAP's pull-back), "releasing", "scaling"
    round: int = 0  # the unfolding round, from 1 (0: before any)
    held: tuple[str, ...] = ()  # FAPs held back so far
    folded: int = 0  # skin triangles folded in the round's pose
    lids: int = 0  # lid vertices in the eye in the round's pose
    fap: str = ""  # the FAP on trial ("trying", "releasing")
    step: int = 0  # the trial, refinement evaluation or scaling step, from 1
    steps: int = 0  # how many trials or scaling steps there are (0: not known)

    def __str__(self) -> str:
        lines = []
        if self.round:
            folds = f"{self.folded} skin triangle{'s' * (self.folded != 1)} folded"
            if self.lids:
                folds += f", {self.lids} lid vertices in the eye"
            lines.append(f"holding the face together, round {self.round} of at most {MAX_ROUNDS}: {folds}")
        if self.held:
            lines.append(f"held back: {', '.join(self.held)}")
        lines.append({"fitting": "fitting the FAPs",
                      "unfolding": "choosing the FAP to hold back",
                      "trying": f"trying {self.fap} held back ({self.step} of {self.steps})",
                      "releasing": f"letting {self.fap} out again as far as the face holds ({self.step} of "
                                   f"{self.steps})",
                      "refining": f"refining on the full deformation (evaluation {self.step})",
                      "scaling": f"still folded: scaling the pose towards neutral ({self.step} of {self.steps})",
                      }.get(self.stage, self.stage))  # fmt: skip
        return "\n".join(lines)


def _quiet(**_) -> None:
    pass


def _names(limits: dict) -> tuple[str, ...]:
    """The names of the FAPs a fit held back (`FitResult.limits`), in the order it held them."""
    return tuple(FAPS[n - 1].name for n in limits)


class Fitter:
    """Fits one deformer's FAPs to targets. Call `refresh` after the deformer's matrix changed (tuning)."""

    def __init__(self, deformer, ridge: float = RIDGE, refine: bool = True, hold_together: bool = True) -> None:
        self.deformer = deformer
        self.ridge = ridge
        self.refine = refine
        self.hold_together = hold_together
        self._checker = None
        self.skin = skin_mask(deformer.rig)
        self.skin_ids = np.nonzero(self.skin)[0]
        self.rows = (3 * self.skin_ids[:, None] + np.arange(3)).ravel()
        self.neutral = deformer.points0
        self.refresh()

    def _probe(self) -> None:
        """Which FAPs move the skin, and which of them do it non-linearly (the lids over the eyeball, a jaw that
        turns): each is tried once at 30% of its range; the refinement differentiates the non-linear ones."""
        d = self.deformer
        rotation = set(HEAD_FAPS) | {n for pair in EYE_ROTATION_FAPS.values() for n in pair}
        faps, self.nonlinear = [], set()
        for f in FAPS[2:]:
            if f.number not in d.supported_faps or f.number in rotation:
                continue
            v = np.zeros(N_FAPS)
            v[f.index] = 0.3 * f.max_value
            full = d.deform(v, couple=False)[self.skin_ids] - self.neutral[self.skin_ids]
            linear = d.displacement(v)[self.skin_ids]
            if np.abs(full).max() > 1e-9 or np.abs(linear).max() > 1e-9:
                faps.append(f.number)
            if np.abs(full - linear).max() > 1e-6:
                self.nonlinear.add(f.number)
        self.faps = np.array(faps, dtype=np.int64)

    def _secant(self, n: int) -> np.ndarray:
        """A non-linear FAP's skin displacement per unit at 30% of its range (its column in the linear step)."""
        f = FAPS[n - 1]
        v = np.zeros(N_FAPS)
        v[f.index] = 0.3 * f.max_value
        moved = self.deformer.deform(v, couple=False)[self.skin_ids] - self.neutral[self.skin_ids]
        return (moved / v[f.index]).ravel()

    def refresh(self) -> None:
        """Recompute the skin block of the FAP→vertex map, its normal matrix and its Cholesky factor."""
        if not hasattr(self, "nonlinear"):
            self._probe()
        cols = self.faps - 1
        a = self.deformer.matrix[self.rows, :].tocsc()[:, cols]
        if self.nonlinear:
            a = sp.hstack([sp.csc_matrix(self._secant(int(n))[:, None]) if n in self.nonlinear else a[:, [k]]
                           for k, n in enumerate(self.faps)], format="csc")  # fmt: skip
        self.a = a.tocsr()
        norms = np.sqrt(np.asarray(a.multiply(a).sum(axis=0)).ravel())
        self.scale = np.where(norms > 0, norms, 1.0)
        g = (a.T @ a).toarray() / np.outer(self.scale, self.scale)
        self.gram = g.copy()
        g[np.diag_indices_from(g)] += self.ridge
        self.chol = cho_factor(g, lower=False)
        self.r = np.triu(self.chol[0])
        self.lower = np.array([FAPS[c].accepted_range[0] for c in cols], dtype=np.float64) * self.scale
        self.upper = np.array([FAPS[c].accepted_range[1] for c in cols], dtype=np.float64) * self.scale

    def solve_linear(self, b: np.ndarray, bounded: bool = True, bounds=None) -> np.ndarray:
        """FAP values (len(self.faps),) in FAPU for skin displacement rows ``b`` (3·n_skin,); ``bounded=False``
        ignores the FAP ranges (how much of a residual the ranges cause); ``bounds``: (lower, upper) in the
        normalised columns, tighter than the ranges."""
        lower, upper = (self.lower, self.upper) if bounds is None else bounds
        h = (self.a.T @ b) / self.scale
        unbounded = cho_solve(self.chol, h)
        if not bounded or (np.all(unbounded >= lower) and np.all(unbounded <= upper)):
            y = unbounded
        else:
            rhs = solve_triangular(self.r, h, trans="T", lower=False)
            y = lsq_linear(self.r, rhs, bounds=(lower, upper), method="bvls").x
        return y / self.scale

    def _vector(self, values: np.ndarray) -> np.ndarray:
        f = np.zeros(N_FAPS)
        f[self.faps - 1] = values
        return f

    def fit(self, target: np.ndarray, progress=None) -> FitResult:
        """The best FAPs for ``target`` (N, 3), in the face's units and order. ``progress(FitProgress)`` is called
        at every step (a pose, ~10–50 ms on the ICT head); whatever it raises ends the fit and propagates (the
        fit keeps its state in locals: the Fitter is ready for the next one)."""
        target = np.asarray(target, dtype=np.float64)
        if target.shape != self.neutral.shape:
            raise FitError(f"a target has the face's {len(self.neutral)} vertices, got {target.shape[0]}")
        delta = (target - self.neutral)[self.skin_ids]
        norm0 = float(np.linalg.norm(delta))
        if norm0 == 0.0:
            raise FitError("the target does not move the skin: there is nothing to fit")
        tell = _quiet if progress is None else (lambda **kw: progress(FitProgress(**kw)))
        tell(stage="fitting")
        bounds = (self.lower, self.upper)
        x = self._solve(delta.ravel(), target, bounds, tell)
        limits: dict[int, tuple[float, float]] = {}
        last_resort = ""
        if self.hold_together:
            x, last_resort = self._unfold(x, delta.ravel(), target, limits, tell)
        res = self.result(x, self._pose(x), target)
        res.held = [*_names(limits), *([last_resort] if last_resort else [])]
        if last_resort:  # every FAP was scaled towards neutral: each is held between 0 and where it ended
            limits.update({int(n): (min(0.0, float(v)), max(0.0, float(v))) for n, v in zip(self.faps, x) if v})
        res.limits = limits
        return res

    def _pose(self, x: np.ndarray) -> np.ndarray:
        return self.deformer.deform(self._vector(x), couple=False)

    def _solve(self, b: np.ndarray, target: np.ndarray, bounds, tell=_quiet) -> np.ndarray:
        x = self.solve_linear(b, bounds=bounds)
        linear = self.neutral[self.skin_ids] + (self.a @ x).reshape(-1, 3)
        if self.refine and np.abs(self._pose(x)[self.skin_ids] - linear).max() > 1e-6:
            x = self._refine(x, target, bounds, tell)
        return x

    @property
    def checker(self):
        """The fold check of this deformer's face (built once, when a fit first needs it)."""
        if self._checker is None:
            self._checker = FaceChecker(self.deformer)
        return self._checker

    def _unfold(self, x: np.ndarray, b: np.ndarray, target: np.ndarray, limits: dict,
                tell=_quiet) -> tuple[np.ndarray, str]:  # fmt: skip
        """(``x``, or the fit with the FAPs that fold its pose held back; what the last resort did, or ""): each
        round the FAP whose pull-back by `PULL_BACK` lowers `FaceChecker.fold_depth` most is bounded there and
        the others are refitted again; ``limits`` gets the bounds of those held back, in FAPU. The culprit's
        mirror twin, where it does at least `TWIN_SHARE` as much the same way, is held back with it: a symmetric
        shape (a pucker) keeps a symmetric fit."""
        ck = self.checker
        lower, upper = self.lower.copy(), self.upper.copy()
        index = {int(n): i for i, n in enumerate(self.faps)}
        groups: list[tuple[int, ...]] = []  # the columns held back, a round's culprit (and twin) together
        for r in range(1, MAX_ROUNDS + 1):
            pts = self._pose(x)
            if ck.fold_depth(pts) == 0.0:
                return self._release(x, pts, b, target, (lower, upper), groups, limits, tell), ""
            here = partial(tell, round=r, held=_names(limits), folded=ck.flipped(pts)[0],
                           lids=ck.lid_penetration(pts)[0])  # fmt: skip
            here(stage="unfolding")
            k = self._culprit(x, pts, ck, here)
            t = index.get(twin(int(self.faps[k])) or 0)  # a symmetric pose is held back symmetrically
            pair = t is not None and x[t] * x[k] > 0 and abs(x[t]) >= TWIN_SHARE * abs(x[k])
            groups.append((k, t) if pair else (k,))
            for j in groups[-1]:
                y = float(x[j] * self.scale[j]) * PULL_BACK
                if y > 0:
                    upper[j] = y
                else:
                    lower[j] = y
                self._hold(limits, j, lower, upper)
            x = self._solve(b, target, (lower, upper), partial(here, held=_names(limits)))
        lo, hi = 0.0, 1.0  # still folded: the largest share of the pose that holds (the neutral face does)
        for i in range(12):
            tell(stage="scaling", held=_names(limits), step=i + 1, steps=12)
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if ck.fold_depth(self._pose(mid * x)) == 0.0 else (lo, mid)
        return lo * x, f"every FAP (× {lo:.2f})"

    def _release(self, x: np.ndarray, pts: np.ndarray, b: np.ndarray, target: np.ndarray, bounds,
                 groups: list, limits: dict, tell=_quiet) -> np.ndarray:  # fmt: skip
        """The held fit ``x`` (pose ``pts``) with each held group, the last held first, let out again: all the
        way, else half its last pull-back; the first whose refit still holds and fits better is kept (``bounds``
        and ``limits`` follow). Why: a pull-back is a coarse step, and a FAP held early may not be needed once
        later ones are held (ICT-FaceKit's jawOpen: thrust_jaw, held at −480, is let out to −600, 0.457 → 0.401).
        The trials are refined fits: a linear one folds where its refinement holds."""
        lower, upper = bounds
        best = self.result(x, pts, target).relative
        for i, group in enumerate(reversed(groups)):
            name = FAPS[self.faps[group[0]] - 1].name
            for share in (None, 0.5 * (1.0 / PULL_BACK - 1.0)):  # None: all the way to the range's end
                tell(stage="releasing", held=_names(limits), fap=name, step=i + 1, steps=len(groups))
                lo, hi = lower.copy(), upper.copy()
                for j in group:
                    if share is None:
                        lo[j], hi[j] = self.lower[j], self.upper[j]
                    else:
                        lo[j] = max(self.lower[j], lo[j] * (1.0 + share)) if lo[j] < 0 else lo[j]
                        hi[j] = min(self.upper[j], hi[j] * (1.0 + share)) if hi[j] > 0 else hi[j]
                y = self._solve(b, target, (lo, hi), tell)
                pts_y = self._pose(y)
                if self.checker.fold_depth(pts_y) == 0.0 and (rel := self.result(y, pts_y, target).relative) < best:
                    x, best, lower[:], upper[:] = y, rel, lo, hi
                    for j in group:
                        self._hold(limits, j, lower, upper)
                    break
        return x

    def _hold(self, limits: dict, j: int, lower: np.ndarray, upper: np.ndarray) -> None:
        """Record column ``j``'s bounds (normalised) in ``limits`` (FAPU), or drop it where they are its range's."""
        n = int(self.faps[j])
        if lower[j] <= self.lower[j] and upper[j] >= self.upper[j]:
            limits.pop(n, None)
        else:
            limits[n] = (float(lower[j] / self.scale[j]), float(upper[j] / self.scale[j]))

    def _culprit(self, x: np.ndarray, pts: np.ndarray, ck, tell=_quiet) -> int:
        """The FAP (index into ``self.faps``) whose pull-back unfolds ``x``'s pose ``pts`` most, judged on the
        triangles turned past `NEAR_FOLD` (the rest cannot fold from a small change)."""
        near = np.nonzero(ck.turn_cosines(pts) < NEAR_FOLD)[0]
        y = np.abs(x * self.scale)
        best, k_best = np.inf, int(np.argmax(y))
        trials = np.nonzero(y > 1e-3 * max(float(y.max()), 1e-12))[0]
        for i, k in enumerate(trials):
            tell(stage="trying", fap=FAPS[self.faps[k] - 1].name, step=i + 1, steps=len(trials))
            v = x.copy()
            v[k] *= PULL_BACK
            depth = ck.fold_depth(self._pose(v), near)
            if depth < best:
                best, k_best = depth, int(k)
        return k_best

    def _refine(self, x: np.ndarray, target: np.ndarray, bounds, tell=_quiet) -> np.ndarray:
        """Least squares on the full deformation, over the FAPs the linear fit uses and the non-linear ones."""
        lower, upper = bounds
        y = np.abs(x * self.scale)  # in mm of motion: the FAPs that matter, not the ridge's tiny values
        active = np.nonzero((y > 1e-4 * max(float(y.max()), 1e-12)) | np.isin(self.faps, list(self.nonlinear)))[0]
        if not len(active):
            return x
        s = self.scale[active]
        goal = target[self.skin_ids].ravel()
        evaluations = [0]

        def resid(y: np.ndarray) -> np.ndarray:
            evaluations[0] += 1
            tell(stage="refining", step=evaluations[0])
            v = x.copy()
            v[active] = y / s
            return self.deformer.deform(self._vector(v), couple=False)[self.skin_ids].ravel() - goal

        lin = (self.a[:, active] / s).toarray()  # the Jacobian: M's columns, the non-linear FAPs' by differences
        lid_cols = [k for k, i in enumerate(active) if self.faps[i] in self.nonlinear]

        def jac(y: np.ndarray) -> np.ndarray:
            j = lin.copy()
            if lid_cols:
                base = resid(y)
                for k in lid_cols:
                    h = 1e-3 * max(1.0, abs(y[k]))
                    step = y.copy()
                    step[k] += h if y[k] + h <= upper[active][k] else -h
                    j[:, k] = (resid(step) - base) / (step[k] - y[k])
            return j

        y0 = np.clip(x[active] * s, lower[active], upper[active])
        with threadpool_limits(limits=REFINE_BLAS_THREADS, user_api="blas"):
            sol = least_squares(resid, y0, jac=jac, bounds=(lower[active], upper[active]),
                                max_nfev=25, tr_solver="lsmr")  # fmt: skip
        out = x.copy()
        if 0.5 * float(sol.fun @ sol.fun) <= 0.5 * float(resid(y0) @ resid(y0)):
            out[active] = sol.x / s
        return out

    def result(self, x: np.ndarray, pts: np.ndarray, target: np.ndarray) -> FitResult:
        err = np.zeros(len(pts))
        ids = self.skin_ids
        err[ids] = np.linalg.norm(pts[ids] - target[ids], axis=1)
        moved = np.zeros(len(pts), dtype=bool)
        moved[ids] = np.linalg.norm(target[ids] - self.neutral[ids], axis=1) > MOVED_MM
        norm0 = float(np.linalg.norm(target[ids] - self.neutral[ids]))
        rms = float(np.sqrt(np.mean(err[moved] ** 2))) if moved.any() else 0.0
        return FitResult(self._vector(x), pts, rms, float(np.linalg.norm(err[ids]) / norm0), err, moved)

    def relative_linear(self, target: np.ndarray, bounded: bool = True, limits: "dict | None" = None) -> float:
        """The relative residual of the linear fit only (what the tuner minimises: no deformation is built);
        ``limits``: a full fit's (`FitResult.limits`), so that the linear fit does not use what folded it."""
        delta = (target - self.neutral)[self.skin_ids].ravel()
        bb = float(delta @ delta)
        bounds = None
        if limits:
            lower, upper = self.lower.copy(), self.upper.copy()
            for k, n in enumerate(self.faps):
                if int(n) in limits:
                    lo, hi = limits[int(n)]
                    lower[k], upper[k] = max(lower[k], lo * self.scale[k]), min(upper[k], hi * self.scale[k])
            bounds = (lower, np.maximum(lower, upper))
        y = self.solve_linear(delta, bounded, bounds) * self.scale
        h = (self.a.T @ delta) / self.scale  # ‖Ax − b‖² = yᵀGy − 2yᵀh + bᵀb, in the normalised columns y
        return float(np.sqrt(max(0.0, float(y @ self.gram @ y) - 2.0 * float(y @ h) + bb) / bb))


def fit_shape(deformer, target: np.ndarray, **kw) -> FitResult:
    """One-shot `Fitter(deformer).fit(target)`."""
    return Fitter(deformer, **kw).fit(target)
