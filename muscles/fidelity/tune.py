"""Tune a rig's muscle sizes to target shapes: the radii and ellipses that lower the summed residual of the fits.

The knobs are each parallel muscle's radius R, each ring muscle's outer ratio and its ellipse (a and b scaled
together), always for a left muscle and its right twin at once: a face's muscles are the same size on both
sides, and a one-sided shape (a left smile) then teaches both. Each knob stays within `BOUNDS` of the built
value, and a change that costs a FAP its support (its feature point no longer moved by 100% ± 2%) is
refused, so the tuned rig keeps the key invariant; so is a change that folds any of `fba face check`'s poses
the built rig holds clean (`muscles.faces.check.named_poses`: the expressions, visemes, closed eyes, turned
head): sizes that fit five scans better may still tear a viseme they never saw. The search is coordinate
descent on the log of each knob, with the step halved when no knob improves; the objective is the mean
relative residual of the linear fits, each kept within what the built rig's full fit held back so that the face
does not fold (`FitResult.limits`: unbounded, the search grew the jaw for a fit the guard then could not use).
Only the knobs of muscles some training fit uses move (`USED_SHARE`). Then full fits have the last word: the
built sizes come back whole if the training shapes' full fits sum no lower with the tuned ones, else each knob the
search moved goes back to its built size where that fits them better (`Tuner.give_back`).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import numpy as np

from codec.faps import FAPS
from muscles.deform import Deformer
from muscles.faces.check import FaceChecker, named_poses
from muscles.fidelity.fit import FitResult, Fitter
from muscles.rig import OrbicularMuscle, ParallelMuscle

#: knob -> (lowest, highest) factor of the built value. Tight on purpose: a tuned rig must still fit shapes it
#: never saw, and the ellipse passes through the control points (changing it much moves their weight off 1).
BOUNDS = {"radius": (0.7, 1.5), "outer_ratio": (0.8, 1.3), "ellipse": (0.9, 1.1)}
#: a muscle gets knobs when it reaches a vertex that some target moves by this share of its largest motion
MOVED_NOTICEABLY = 0.05
#: a target teaches the sizes of the muscles whose FAPs its fit uses: by at least this share of the FAP's range
USED_SHARE = 0.05
FIRST_STEP = math.log(1.2)
LAST_STEP = math.log(1.03)


def twin_name(name: str) -> str:
    """The muscle on the other side (``brow_l_inner`` ↔ ``brow_r_inner``), or the name itself (``jaw``)."""
    parts = name.split("_")
    swapped = ["r" if p == "l" else "l" if p == "r" else p for p in parts]
    return "_".join(swapped)


@dataclass
class Knob:
    muscles: tuple[str, ...]
    param: str  # "radius", "outer_ratio" or "ellipse"
    base: dict[str, tuple[float, ...]]  # built values per muscle
    log_factor: float = 0.0

    @property
    def label(self) -> str:
        return f"{'/'.join(self.muscles)}.{self.param}"

    def factor(self) -> float:
        return math.exp(self.log_factor)

    @property
    def moved(self) -> bool:
        """Whether the knob is off its built value."""
        return abs(self.log_factor) > 1e-9

    def apply(self, rig, log_factor: float) -> None:
        self.log_factor = log_factor
        k = math.exp(log_factor)
        for name in self.muscles:
            m = rig.muscle(name)
            if self.param == "radius":
                m.radius = self.base[name][0] * k
            elif self.param == "outer_ratio":
                m.outer_ratio = max(1.05, self.base[name][0] * k)
            else:
                m.a, m.b = self.base[name][0] * k, self.base[name][1] * k


@dataclass
class TuneReport:
    names: list[str]
    start: dict[str, FitResult]  # each target's full fit with the sizes as they were
    end: dict[str, FitResult]  # and with the tuned sizes (a caller need not fit again: seconds on the ICT head)
    changes: list[tuple[str, float]] = field(default_factory=list)  # (knob, factor) for the knobs that moved
    evaluations: int = 0
    seconds: float = 0.0

    @property
    def before(self) -> list[float]:
        return [self.start[n].relative for n in self.names]

    @property
    def after(self) -> list[float]:
        return [self.end[n].relative for n in self.names]


def _knobs(rig, deformer: Deformer, moved: np.ndarray, only: "set[str] | None" = None) -> list[Knob]:
    """One knob per size parameter of the muscles that reach a vertex some target moves (twins together),
    or of the muscles named in ``only`` (and their twins)."""
    seen: set[str] = set()
    knobs: list[Knob] = []
    for m in rig.muscles:
        if m.name in seen or (only is not None and m.name not in only and twin_name(m.name) not in only):
            continue
        names = tuple(dict.fromkeys(n for n in (m.name, twin_name(m.name)) if any(x.name == n for x in rig.muscles)))
        seen.update(names)
        if not any((deformer.weights(n)[moved] > 0).any() for n in names):
            continue
        ms = [rig.muscle(n) for n in names]
        if isinstance(m, ParallelMuscle):
            knobs.append(Knob(names, "radius", {x.name: (x.radius,) for x in ms}))
        elif isinstance(m, OrbicularMuscle):
            knobs.append(Knob(names, "outer_ratio", {x.name: (x.outer_ratio,) for x in ms}))
            knobs.append(Knob(names, "ellipse", {x.name: (x.a, x.b) for x in ms}))
    return knobs


class Tuner:
    """Tunes a copy of ``rig`` for ``face`` to the targets; `rig` holds the result."""

    def __init__(self, face, rig, targets: dict[str, np.ndarray], muscles: "list[str] | None" = None) -> None:
        if not targets:
            raise ValueError("tuning needs at least one target shape")
        for n in muscles or []:
            rig.muscle(n)  # KeyError naming the muscles there are
        self.face = face
        self.rig = copy.deepcopy(rig)
        self.targets = targets
        self.deformer = Deformer(face, self.rig)
        self.fitter = Fitter(self.deformer)
        self.support = frozenset(self.deformer.supported_faps)
        ids = self.fitter.skin_ids
        self.moved = np.zeros(face.n_vertices, dtype=bool)
        for t in targets.values():  # noticeably: a scan moves every vertex a little, the ears included
            dist = np.linalg.norm(t[ids] - self.fitter.neutral[ids], axis=1)
            self.moved[ids] |= dist > max(MOVED_NOTICEABLY * float(dist.max()), 0.05)
        self.knobs = _knobs(self.rig, self.deformer, self.moved, None if muscles is None else set(muscles))
        self.evaluations = 0
        self.limits: dict[str, dict] = {}  # per target, `FitResult.limits` of its full fit (set by `run`)
        self.checker = FaceChecker(self.deformer)
        poses = named_poses(self.rig, self.deformer.points0)
        self.poses = {n: v for n, v in poses.items() if self.checker.defects(self.deformer.deform(v)).fold_free}

    def holds_together(self) -> bool:
        """Whether every check pose the built rig held clean is still clean (no flipped triangle, no lid in an
        eye) with the sizes as they are now."""
        return all(self.checker.defects(self.deformer.deform(v)).fold_free for v in self.poses.values())

    def objective(self, names: "list[str] | None" = None) -> float:
        """Mean relative residual of the linear fits of the targets (all, or the named ones)."""
        self.evaluations += 1
        use = names if names is not None else list(self.targets)
        return float(np.mean([self.fitter.relative_linear(self.targets[n], limits=self.limits.get(n)) for n in use]))

    def _set(self, knob: Knob, log_factor: float) -> bool:
        """Apply a knob value; False (and nothing changed) when it costs a FAP its support."""
        old = knob.log_factor
        knob.apply(self.rig, log_factor)
        for n in knob.muscles:
            self.deformer.update_muscle(n)
        if self.support <= self.deformer.supported_faps:
            self.fitter.refresh()
            return True
        knob.apply(self.rig, old)
        for n in knob.muscles:
            self.deformer.update_muscle(n)
        self.fitter.refresh()
        return False

    def run(self, train: "list[str] | None" = None, budget_s: float = 600.0, progress=None,
            fit_progress=None) -> TuneReport:  # fmt: skip
        """Coordinate descent on the knobs over the ``train`` targets (default all), for at most ``budget_s``
        seconds; then every size goes back to the built one if the training shapes' full fits sum no lower,
        else `give_back`; report every target's full-fit residual before and after. ``progress(knob,
        best)`` after each knob of the search, ``fit_progress`` during the full fits (`Fitter.fit`'s: they take
        seconds where a pose folds), `give_back`'s included."""
        names = list(self.targets)
        train = names if train is None else train
        fits = {n: self.fitter.fit(self.targets[n], progress=fit_progress) for n in names}
        self.limits = {n: fits[n].limits for n in names}  # the search's linear fits keep what the guard held back
        knobs = [k for k in self.knobs if self._used(k, [fits[n] for n in train])]
        t0 = time.monotonic()  # the budget is the search's: the full fits before and after are not counted
        best = self.objective(train)
        step = FIRST_STEP
        while step >= LAST_STEP and time.monotonic() - t0 < budget_s:
            improved = False
            for knob in knobs:
                lo, hi = (math.log(b) for b in BOUNDS[knob.param])
                here = knob.log_factor
                for cand in (here + step, here - step):
                    cand = min(hi, max(lo, cand))
                    if abs(cand - here) < 1e-9 or not self._set(knob, cand):
                        continue
                    value = self.objective(train)
                    if value < best - 1e-5 and self.holds_together():
                        best, here, improved = value, cand, True
                        break
                    self._set(knob, here)
                if progress:
                    progress(knob, best)
                if time.monotonic() - t0 >= budget_s:
                    break
            if not improved:
                step /= 2
        end = {n: self.fitter.fit(self.targets[n], progress=fit_progress) for n in names}
        if sum(end[n].relative for n in train) >= sum(fits[n].relative for n in train):
            for knob in [k for k in self.knobs if k.moved]:  # the built sizes fit better
                self._set(knob, 0.0)
            end = dict(fits)
        elif self.give_back(train, end, fit_progress):
            end.update({n: self.fitter.fit(self.targets[n], progress=fit_progress) for n in names if n not in train})
        changes = [(k.label, round(k.factor(), 4)) for k in self.knobs if k.moved]
        return TuneReport(names, fits, end, changes, self.evaluations, time.monotonic() - t0)

    def give_back(self, train: list[str], end: dict[str, FitResult], fit_progress=None) -> bool:
        """Each moved knob, in turn, back at its built size: kept there when the training shapes' full fits
        sum lower so (``end`` then gets those fits) and the check poses hold; whether any went back. Why: the
        search sees linear fits, and the guarded full fit answers a size unevenly (the ICT head's jaw radius
        × 1.2 alone took jawOpen's fit from 0.478 to 0.527 while its linear fit improved)."""
        total = sum(end[n].relative for n in train)
        gave_back = False
        for knob in [k for k in self.knobs if k.moved]:
            here = knob.log_factor
            if not self._set(knob, 0.0):
                continue
            if self.holds_together():
                trial = {n: self.fitter.fit(self.targets[n], progress=fit_progress) for n in train}
                if (s := sum(r.relative for r in trial.values())) < total - 1e-4:
                    total, gave_back = s, True
                    end.update(trial)
                    continue
            self._set(knob, here)
        return gave_back

    def _used(self, knob: Knob, fits: list[FitResult]) -> bool:
        """Whether some training fit uses one of the knob's muscles' FAPs (`USED_SHARE` of its range). Why: the
        search moves a muscle a shape barely uses if that helps the shape a little (the blink's fit sends the
        brows −3 of 900; tuned on the four other shapes, the brows grew × 1.2–1.4 and fitted the raised brow
        worse than the built rig did: 0.494 against 0.446)."""
        for f in {f for name in knob.muscles for f in self.rig.muscle(name).all_faps()}:
            lo, hi = FAPS[f - 1].accepted_range
            if any(abs(r.faps[f - 1]) >= USED_SHARE * max(abs(lo), abs(hi)) for r in fits):
                return True
        return False
