"""The Xface fixture streams through the resolver and the deformer: finite, bounded, no FAP ignored silently."""

from __future__ import annotations

import numpy as np
import pytest

from codec.fapfile import read_fap
from muscles.deform import Deformer
from muscles.faces.synthetic import synthetic_face
from muscles.resolve import FrameResolver
from muscles.rig_build import build_rig
from tests.conftest import xface_params

_D: list[Deformer] = []


def _deformer() -> Deformer:
    if not _D:
        face = synthetic_face()
        _D.append(Deformer(face, build_rig(face)))
    return _D[0]


@pytest.mark.parametrize("path", xface_params())
def test_fixture_stream_deforms_within_bounds(path):
    d = _deformer()
    seq = read_fap(path)
    frames = FrameResolver().resolve_all(seq)
    used = {int(i) + 1 for i in np.nonzero(np.abs(frames).max(axis=0))[0]}
    assert used <= d.supported_faps | {1, 2}, sorted(used - d.supported_faps)
    worst = 0.0
    for v in frames[:: max(1, len(frames) // 12)]:
        no_head = v.copy()
        no_head[47:50] = 0  # head turns move the whole head; bound the muscles' own motion
        pts = d.deform(no_head)
        assert np.all(np.isfinite(pts))
        worst = max(worst, float(np.linalg.norm(pts - d.points0, axis=1).max()))
    # the stream visibly moves the face, and nothing flies off (fear.fap drops the lower lip by jaw 712 + lip 870
    # units, about 42 mm on this face: its own data, not a runaway)
    assert 0.5 < worst < 60.0
