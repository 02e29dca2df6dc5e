"""Round trips of the predictive-mode FBA codec on the Xface fixtures and synthetic sequences."""

from fractions import Fraction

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


def _fixture_like(n: int = 80) -> FapSequence:
    rng = np.random.default_rng(11)
    seq = FapSequence.empty(n)
    seq.mask[:, 2:30] = True
    seq.values[:, 2:30] = np.cumsum(rng.integers(-20, 21, (n, 28)), axis=0)
    return seq


def test_resync_skips_to_the_next_i_plane_and_reports_the_loss():
    from codec.bitstream import decode_full
    from codec.errors import BitstreamError

    seq = _fixture_like()
    data = bytearray(encode(seq, quant=1, start_codes=True, intra_period=20))
    planes = [i for i in range(len(data) - 3) if data[i:i + 4] == b"\x00\x00\x01\xbb"]
    assert len(planes) == 4
    for i in range(planes[1] + 12, planes[1] + 40):  # wreck the second group of pictures
        data[i] = 0xFF
    with pytest.raises(BitstreamError):
        decode(bytes(data))
    res = decode_full(bytes(data), resync=True)
    assert len(res.events) == 1 and res.events[0].resumed_at == planes[2] * 8
    ev = res.events[0]
    assert "resync" in res.sequence.comments[0]
    # the frames after the loss keep their place in time (issue 17): the I-plane's time code says where
    assert (ev.last_frame, ev.resumed_frame, ev.frames_lost, res.frames_lost) == (19, 40, 20, 20)
    assert "20 frames lost (frames 20..39)" in str(ev) and ev.searched_from <= ev.resumed_at
    assert int(str(ev).split(" bytes skipped")[0].rsplit(" ", 1)[1]) >= 0
    out = res.sequence
    assert len(out) == len(seq) and np.array_equal(out.frame_numbers, seq.frame_numbers)
    assert (out.values[20:40] == out.values[19]).all()  # the lost frames hold the last good one
    # the frames of the third and fourth groups decode exactly (quant 1, QP 1..4 FAPs: within qstep/2)
    tail = out.values[-40:, 2:30]
    err = np.abs(tail - seq.values[-40:, 2:30])
    assert (err <= QP[2:30] / 2).all()
    gaps = decode_full(bytes(data), resync=True, fill_skipped=False).sequence.frame_numbers
    assert gaps.tolist() == list(range(20)) + list(range(40, 80))


def test_cli_encode_info_decode(tmp_path, capsys):
    from codec.fapfile import write_fap
    from muscles.cli.main import run

    seq = _fixture_like(30)
    src = tmp_path / "in.fap"
    write_fap(seq, src)
    fba = tmp_path / "out.fba"
    assert run(["encode", str(src), str(fba), "--quant", "2", "--start-codes", "--policy", "plain"]) == 0
    assert fba.read_bytes()[:4] == b"\x00\x00\x01\xba"
    assert run(["info", str(fba)]) == 0
    info = capsys.readouterr().out
    assert "frames:      30\n" in info and "2 I, 28 P" in info and "fap_quant:   2" in info
    back = tmp_path / "back.fap"
    assert run(["decode", str(fba), str(back)]) == 0
    assert len(read_fap(back)) == 30
    fba.write_bytes(fba.read_bytes()[:-9])
    assert run(["decode", str(fba), str(back)]) == 1
    assert "bit offset" in capsys.readouterr().err


def test_stream_stats_counts_planes_and_bits():
    from codec.bitstream import stream_stats

    seq = _fixture_like(60)
    data = encode(seq, quant=1, policy="plain")
    s = stream_stats(data)
    assert (s.frames, s.i_planes, s.p_planes) == (60, 3, 57)
    overhead = len(data) * 8 - s.bits_per_frame.sum()  # object start code, stuffing (1..8 bits), end code
    assert 65 <= overhead <= 72
    assert s.group_bits[0] == 0 and s.group_bits[1] > 0 and s.group_bits[2] > 0
    assert abs(s.kbit_per_s - len(data) * 8 / (60 / 25) / 1000) < 1e-9


def test_skipped_frames_line_up_in_decode_and_stats():
    from codec.bitstream import decode_full, stream_stats

    seq = _fixture_like(40)
    seq.values[10:20] = seq.values[10]  # a hold: frames 11..19 repeat frame 10
    data = encode(seq, quant=1)
    planes = decode(data, fill_skipped=False)
    assert len(planes) == 31 and 11 not in planes.frame_numbers
    out = decode(data)
    assert len(out) == 40 and (out.values[11:20] == out.values[10]).all()
    assert _max_ratio(seq, out, 1) <= 1.0
    s = stream_stats(data)
    assert (s.frames, s.planes, s.skipped_frames) == (40, 31, 9)
    assert len(s.bits_per_frame) == 40 and (s.bits_per_frame[11:20] == 0).all()
    assert len(decode_full(data, collect=True).planes) == 40


def test_dct_mode_dispatch_is_explicit():
    seq = _fixture_like(40)
    try:
        import codec.dct.stream  # noqa: F401
    except ImportError:
        with pytest.raises(EncodeError, match="DCT mode not available"):
            encode(seq, mode="dct")
    else:  # the seam: encode dispatches to codec.dct.stream, decode hands coding_type 1 planes to it
        from codec.bitstream import stream_stats

        data = encode(seq, quant=1, mode="dct")
        out = decode(data)
        assert len(out) == 40 and np.array_equal(out.mask, seq.mask)
        stats = stream_stats(data)
        assert stats.mode == "dct" and len(stats.bits_per_frame) == 40
        assert any("DCT" in line for line in stats.notes)
    with pytest.raises(EncodeError, match="unknown mode"):
        encode(seq, mode="wavelet")


@pytest.mark.parametrize("path", xface_params())
def test_every_quant_within_bound(path):
    seq = read_fap(path).slice(0, 40)
    for quant in range(1, 32):
        assert _max_ratio(seq, decode(encode(seq, quant=quant)), quant) <= 1.0


def test_bare_plane_start_code_is_accepted_and_reported():
    from codec.bitstream import decode_full

    seq = _fixture_like(10)
    data = encode(seq, quant=1, start_codes=True)
    assert data[4:9] == b"\x7f\x00\x00\x01\xbb"  # stuffing after the (aligned) object start code
    bare = data[:4] + data[5:]
    res = decode_full(bare)
    assert res.sequence.equals(decode(data))
    assert any("without next_start_code() stuffing" in n for n in res.notes)


@pytest.mark.parametrize("fps", [Fraction(25), Fraction(30000, 1001), Fraction(24000, 1001), Fraction(25, 2),
                                 Fraction(255), Fraction(1, 16)])
def test_frame_rates_round_trip(fps):
    seq = _fixture_like(5)
    seq.fps = fps
    assert decode(encode(seq)).fps == fps


@pytest.mark.parametrize("fps", [Fraction(256), Fraction(1, 3)])
def test_unrepresentable_frame_rate_refused(fps):
    seq = _fixture_like(5)
    seq.fps = fps
    with pytest.raises(EncodeError, match="frame rate"):
        encode(seq)


def test_time_code_is_parsed_and_marker_checked():
    from codec.bitio import BitWriter
    from codec.errors import BitstreamError

    def stream(marker: str) -> bytes:
        w = BitWriter()
        w.write(0x000001BA, 32)
        # I-plane with a time code 01:02:03 and nothing masked; the (empty) FAP segment is '01'
        w.write_bits_str("1 01 0 1 00001 000010 " + marker + " 000011 0")
        w.write_bits_str("00000" + "100" * 10 + "00" + "0000" + "01")
        w.next_start_code()
        w.write(0x000001B1, 32)
        return w.getvalue()

    assert len(decode(stream("1"))) == 1
    with pytest.raises(BitstreamError, match="marker"):
        decode(stream("0"))
