"""Muscle tuning: reading and changing one muscle's parameters in the scene's rig (no Qt).

Each change goes to the rig object, then to the deformer (`update_muscle`, which rebuilds only
that muscle's columns), then out through `changed(name)` so the window re-renders and the overlays
redraw. Rules are validated by the rig module itself (a round trip through `rig_from_dict`), so the
editor does not keep a second copy of the rig's rules.
"""

from __future__ import annotations

import json

import numpy as np
from psygnal import Signal

#: editable parameters per muscle kind: name -> (label, minimum exclusive, maximum)
PARAMS: dict[str, dict[str, tuple[str, float, float]]] = {
    "parallel": {"radius": ("R (mm)", 0.0, 200.0)},
    "orbicular": {
        "centre_x": ("centre x (mm)", -500.0, 500.0),
        "centre_y": ("centre y (mm)", -500.0, 500.0),
        "centre_z": ("centre z (mm)", -500.0, 500.0),
        "a": ("a (mm)", 0.0, 200.0),
        "b": ("b (mm)", 0.0, 200.0),
        "angle": ("angle (rad)", -np.pi - 1e-9, np.pi),
        "outer_ratio": ("R (outer ratio)", 1.0, 20.0),
    },
}


class TuningError(ValueError):
    """A parameter value the muscle cannot take; the message names the muscle and the field."""


class MuscleTuning:
    changed = Signal(str)

    def __init__(self, scene) -> None:
        self.scene = scene

    @property
    def rig(self):
        return self.scene.rig

    def names(self) -> list[str]:
        return [] if self.rig is None else [m.name for m in self.rig.muscles]

    def muscle(self, name: str):
        return self.rig.muscle(name)

    def params(self, name: str) -> dict[str, tuple[str, float, float]]:
        return PARAMS[self.muscle(name).kind]

    def get(self, name: str, param: str) -> float:
        m = self.muscle(name)
        if param.startswith("centre_"):
            return float(m.centre["xyz".index(param[-1])])
        return float(getattr(m, param))

    def set(self, name: str, param: str, value: float) -> None:
        """Set one numeric parameter; TuningError if outside what the muscle model allows."""
        m = self.muscle(name)
        spec = self.params(name).get(param)
        if spec is None:
            raise TuningError(f"muscle {name}: no parameter {param!r} (has {', '.join(self.params(name))})")
        label, low, high = spec
        value = float(value)
        if not (low < value <= high) or not np.isfinite(value):
            raise TuningError(f"muscle {name}.{param} = {value:g}: must be in ({low:g}, {high:g}]")
        if self.get(name, param) == value:
            return
        if param.startswith("centre_"):
            c = np.asarray(m.centre, dtype=np.float64).copy()
            c["xyz".index(param[-1])] = value
            m.centre = c
        else:
            setattr(m, param, value)
        self._rebuild(name)

    # -- rules -----------------------------------------------------------------------------------
    def rules_text(self, name: str) -> str:
        return json.dumps(self.muscle(name).rules.to_dict())

    def set_rules_text(self, name: str, text: str) -> None:
        """Replace a muscle's rules from JSON ({"exclude": [...], "attenuate": {...}, ...}), validated by the rig."""
        from muscles.rig import RigError
        from muscles.rig_file import check_rig, rig_from_dict

        try:
            rules = json.loads(text)
        except json.JSONDecodeError as e:
            raise TuningError(f"muscle {name} rules, column {e.colno}: not valid JSON ({e.msg})") from None
        d = self.rig.to_dict()
        i = next(k for k, m in enumerate(d["muscles"]) if m["name"] == name)
        d["muscles"][i]["rules"] = rules
        try:
            new = rig_from_dict(d, f"muscle {name}")
            check_rig(new, f"muscle {name}")
        except RigError as e:
            raise TuningError(str(e)) from None
        if new.muscles[i].rules == self.rig.muscles[i].rules:
            return
        self.rig.muscles[i].rules = new.muscles[i].rules
        self._rebuild(name)

    def _rebuild(self, name: str) -> None:
        d = self.scene.deformer
        if d is not None:
            d.update_muscle(name)
        self.changed.emit(name)
