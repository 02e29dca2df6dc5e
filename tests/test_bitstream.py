"""Round trips of the predictive-mode FBA codec on the Xface fixtures and synthetic sequences."""

import numpy as np
import pytest

from codec.bitstream import decode, encode, fill_skipped
from codec.errors import EncodeError
from codec.fapfile import read_fap
from codec.faps import QP
from codec.sequence import FapSequence
from tests.conftest import xface_params


def _max_ratio(seq: FapSequence, out: FapSequence, quant: int) -> float:
    """Largest |error| / (qstep/2) over sent low-level values (<= 1 means within the bound)."""
    out = fill_skipped(out)
    assert np.array_equal(out.frame_numbers, seq.frame_numbers)
    assert np.array_equal(out.mask, seq.mask)
    err = np.abs(np.where(seq.mask, out.values - seq.values, 0))[:, 2:]
    half = (QP[2:] * max(quant, 1)) / 2 if quant else np.full(66, 0.5)
    return float((err / half).max()) if err.size else 0.0


@pytest.mark.parametrize("path", xface_params())
@pytest.mark.parametrize("policy", ["plain", "default"])
@pytest.mark.parametrize("quant", [1, 2, 4, 8, 31])
def test_fixture_round_trip_within_bound(path, policy, quant):
    seq = read_fap(path)
    out = decode(encode(seq, quant=quant, policy=policy))
    assert _max_ratio(seq, out, quant) <= 1.0


def test_quant0_lossless_where_representable():
    rng = np.random.default_rng(5)
    seq = FapSequence.empty(60)
    seq.mask[:, 2:23] = True
    seq.values[:, 2:23] = np.cumsum(rng.integers(-40, 41, (60, 21)), axis=0).clip(-1860, 1860)
    out = decode(encode(seq, quant=0))
    assert out.equals(seq)


def test_quant0_refuses_values_beyond_1860_levels():
    seq = FapSequence.empty(3)
    seq.mask[:, 48] = True  # head_yaw
    seq.values[:, 48] = [0, 100, 1861]
    seq.values[1, 48] = 1861
    seq.values[0, 48] = 1861
    with pytest.raises(EncodeError, match="head_yaw.*1860"):
        encode(seq, quant=0)
