"""The .fap text format: fixtures, round trips and errors with their line numbers."""

from fractions import Fraction

import numpy as np
import pytest

from codec.errors import FapFileError
from codec.fapfile import format_fap, parse_fap, read_fap, write_fap
from codec.sequence import FapSequence, validate
from tests.conftest import xface_params

MASK_ALL_LOW = "0 0 " + " ".join(["1"] * 66)


def _frame(n, values=None):
    vals = values if values is not None else list(range(66))
    return f"{MASK_ALL_LOW}\n{n} " + " ".join(map(str, vals))


@pytest.mark.parametrize("path", xface_params())
def test_fixtures_parse_and_round_trip(path):
    seq = read_fap(path)
    assert len(seq) in (107, 108) and seq.fps == 25
    again = parse_fap(format_fap(seq))
    assert again.equals(seq)
    assert again.name == seq.name
    assert format_fap(again) == format_fap(seq)


def test_joy_fixture_header(xface_dir):
    seq = read_fap(xface_dir / "joy.fap")
    assert len(seq) == 108 and seq.fps == 25
    assert seq.name.endswith("TempFile")
    active = seq.mask.any(axis=0)
    assert active[2] and not active[0]  # open_jaw sent, no visemes


def test_high_level_tokens_and_skipping_frame_numbers():
    mask = ["0"] * 68
    mask[0] = mask[1] = mask[2] = "1"
    text = (
        "# a comment\r\n2.1 talk 30 2\r\n"
        + " ".join(mask) + "\r\n0 3 10 40 1 1 63 0 0 1 0 120\r\n"
        + " ".join(mask) + "\r\n5 3 10 20 0 2 30 1 10 0 0 -4\r\n"
    )
    seq = parse_fap(text)
    assert seq.comments == ["a comment"]
    assert seq.frame_numbers.tolist() == [0, 5]
    assert seq.viseme[0].tolist() == [3, 10, 40, 1]
    assert seq.expression[1].tolist() == [2, 30, 1, 10, 0, 0]
    assert seq.values[:, 2].tolist() == [120, -4]
    assert parse_fap(format_fap(seq)).equals(seq)


def test_versions_20_and_22_headers_and_fractional_fps():
    for version in ("2.0", "2.2"):
        seq = parse_fap(f"{version} x 29.97 1\n{_frame(0)}\n")
        assert seq.fps == pytest.approx(29.97)
    seq = parse_fap("2.1 a name with spaces 25 1\n" + _frame(0) + "\n")
    assert seq.name == "a name with spaces"


def test_write_is_atomic_and_lossless(tmp_path):
    seq = FapSequence.empty(3, fps=25, name="t")
    seq.mask[:, 2:5] = True
    seq.values[:, 2:5] = [[1, -2, 3], [4, 5, -6], [7, 8, 9]]
    p = tmp_path / "out.fap"
    write_fap(seq, p)
    assert read_fap(p).equals(seq)
    assert [x.name for x in tmp_path.iterdir()] == ["out.fap"]


@pytest.mark.parametrize(
    "text, line, match",
    [
        ("", None, "empty file"),
        ("2.1 x 25\n", 1, "header"),
        ("9.9 x 25 1\n" + _frame(0), 1, "unknown version"),
        ("2.1 x fast 1\n" + _frame(0), 1, "frame rate"),
        ("2.1 x 25 two\n" + _frame(0), 1, "number of frames"),
        ("2.1 x 25 1\n0 1 0\n0 1\n", 2, "expected 68 mask bits, found 3"),
        ("2.1 x 25 1\n" + MASK_ALL_LOW.replace("1", "2", 1) + "\n0\n", 2, "must be 0 or 1"),
        ("2.1 x 25 1\n" + MASK_ALL_LOW + "\n0 1 2\n", 3, "expected 67 numbers"),
        ("2.1 x 25 1\n" + MASK_ALL_LOW + "\n0 " + " ".join(["1"] * 65) + " 1.5\n", 3, "expected an integer"),
        ("2.1 x 25 2\n" + _frame(0) + "\n", 3, "truncated"),
        ("2.1 x 25 2\n" + _frame(0) + "\n" + MASK_ALL_LOW + "\n", 4, "mask line but no data line"),
        ("2.1 x 25 1\n" + _frame(0) + "\n" + _frame(1) + "\n", 4, "more lines follow"),
        ("2.1 x 25 2\n" + _frame(3) + "\n" + _frame(2) + "\n", 5, "does not follow"),
    ],
)
def test_errors_name_file_and_line(text, line, match):
    with pytest.raises(FapFileError, match=match) as info:
        parse_fap(text, "bad.fap")
    assert info.value.line == line
    assert str(info.value).startswith("bad.fap:" if line else "bad.fap")
    if line:
        assert str(info.value).startswith(f"bad.fap:{line}:")


def test_comment_lines_count_for_line_numbers():
    text = "# one\n# two\n2.1 x 25 1\n" + MASK_ALL_LOW + "\n0 1\n"
    with pytest.raises(FapFileError) as info:
        parse_fap(text, "c.fap")
    assert info.value.line == 5


def test_binary_garbage_is_a_fap_file_error(tmp_path):
    p = tmp_path / "g.fap"
    p.write_bytes(b"2.1 x 25 1\n\xff\xfe")
    with pytest.raises(FapFileError, match="not UTF-8"):
        read_fap(p)


def test_validator_names_frame_and_fap():
    seq = FapSequence.empty(2)
    seq.mask[1, 2] = True
    seq.values[1, 2] = -10  # open_jaw is unidirectional
    seq.mask[0, 0] = True
    seq.viseme[0] = [15, 0, 0, 0]
    issues = validate(seq)
    assert [str(i).split(":")[0] for i in issues] == ["frame 0 (index 0)", "frame 1 (index 1)"]
    assert issues[0].field == "viseme_select1" and issues[1].field == "open_jaw"
    assert validate(FapSequence.empty(3)) == []


def test_held_keeps_previous_values():
    seq = FapSequence.empty(3)
    seq.mask[0, 5] = True
    seq.values[0, 5] = 40
    seq.values[1, 5] = 999  # not sent: must not be seen
    held = seq.held()
    assert held.values[:, 5].tolist() == [40, 40, 40]
    assert np.array_equal(seq.values[1, 5], 999)


def test_ntsc_rates_round_trip_through_a_fap_file():
    """The writer writes 30000/1001 as 29.970030; the reader takes that back as 30000/1001 (issue 17)."""
    from codec.bitstream import decode, encode

    for fps in (Fraction(30000, 1001), Fraction(24000, 1001), Fraction(60000, 1001)):
        seq = FapSequence.empty(3, fps=fps)
        seq.mask[:, 2] = True
        seq.values[:, 2] = [10, 20, 30]
        text = format_fap(decode(encode(seq)))
        assert f"{float(fps):.6f}" in text.splitlines()[0]
        back = parse_fap(text)
        assert back.fps == fps
        assert decode(encode(back)).fps == fps
    assert parse_fap("2.1 x 29.97 1\n" + _frame(0) + "\n").fps == Fraction(2997, 100)  # not snapped: 3e-5 away


def test_a_huge_declared_frame_count_allocates_nothing():
    import tracemalloc

    tracemalloc.start()
    with pytest.raises(FapFileError, match="truncated") as e:
        parse_fap("2.1 x 25 1000000000\n" + _frame(0) + "\n", "huge.fap")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 2_000_000 and e.value.line == 3


def test_bom_and_utf8_names_are_read(tmp_path):
    p = tmp_path / "bom.fap"
    p.write_bytes(b"\xef\xbb\xbf# caf\xc3\xa9\n2.1 Gesicht \xc3\xa4 25 1\n" + _frame(0).encode() + b"\n")
    seq = read_fap(p)
    assert seq.name == "Gesicht \u00e4" and seq.comments == ["caf\u00e9"] and len(seq) == 1
