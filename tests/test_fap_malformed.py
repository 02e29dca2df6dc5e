"""A broad set of malformed (and arguably valid) .fap files through `fba info` and `fba encode` (issue 17).

Every rejection is one line on stderr, `fba CMD: error: ...`, naming the file (and the line where the problem is on
one), with exit 1: no traceback, no hang (an alarm stops a run after 20 s), no huge allocation. The inputs that are
arguably valid (a UTF-8 byte-order mark, a non-ASCII name, CRLF, NTSC rates) are accepted.
"""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from muscles.cli.main import main

LOW = "0 0 " + " ".join(["1"] * 66)  # FAPs 3..68
ONE = "0 0 1" + " 0" * 65  # open_jaw only
VALUES = " ".join(["10"] * 66)


def fap(*frames: str, header: str = "2.1 test 25 {n}") -> str:
    return header.format(n=len(frames)) + "\n" + "".join(frames)


def frame(number, values=VALUES, mask=LOW) -> str:
    return f"{mask}\n{number} {values}\n"


def jaw(number, value=100) -> str:
    return frame(number, str(value), ONE)


BIG = 2**63
# (id, content, the line the error names: a number, None for an error naming only the file, "ok" when accepted,
#  or "parse-ok" when `fba info` accepts it and encoding must refuse it)
CASES = [
    ("empty", "", None),
    ("only-comments", "# one\n# two\n", None),
    ("blank-lines", "\n\n  \n", None),
    ("header-3-tokens", "2.1 x 25\n", 1),
    ("header-1-token", "2.1\n", 1),
    ("unknown-version", "9.9 x 25 1\n" + jaw(0), 1),
    ("version-word", "two x 25 1\n" + jaw(0), 1),
    ("fps-word", "2.1 x fast 1\n" + jaw(0), 1),
    ("fps-zero", "2.1 x 0 1\n" + jaw(0), 1),
    ("fps-negative", "2.1 x -25 1\n" + jaw(0), 1),
    ("fps-1e400", "2.1 x 1e400 1\n" + jaw(0), 1),
    ("fps-1e-400", "2.1 x 1e-400 1\n" + jaw(0), 1),
    ("fps-inf", "2.1 x inf 1\n" + jaw(0), 1),
    ("fps-nan", "2.1 x nan 1\n" + jaw(0), 1),
    ("fps-div-zero", "2.1 x 25/0 1\n" + jaw(0), 1),
    ("fps-400-digits", "2.1 x " + "9" * 400 + " 1\n" + jaw(0), 1),
    ("fps-2000", "2.1 x 2000 1\n" + jaw(0), 1),
    ("frames-word", "2.1 x 25 two\n" + jaw(0), 1),
    ("frames-negative", "2.1 x 25 -1\n" + jaw(0), 1),
    ("frames-float", "2.1 x 25 1.0\n" + jaw(0), 1),
    ("frames-exponent", "2.1 x 25 1e9\n" + jaw(0), 1),
    ("frames-10e9", "2.1 x 25 1000000000\n" + jaw(0), 3),  # the body has 1 frame: truncated, nothing allocated
    ("frames-beyond-int64", f"2.1 x 25 {BIG}\n" + jaw(0), 1),
    ("frames-underscore", "2.1 x 25 1_0\n" + jaw(0), 1),
    ("frames-zero", "2.1 x 25 0\n", "parse-ok"),
    ("frames-zero-with-body", "2.1 x 25 0\n" + jaw(0), 2),
    ("mask-3-bits", "2.1 x 25 1\n0 1 0\n0 1\n", 2),
    ("mask-69-bits", "2.1 x 25 1\n" + ONE + " 0\n0 5\n", 2),
    ("mask-bit-2", "2.1 x 25 1\n" + ONE.replace("1", "2") + "\n0 5\n", 2),
    ("mask-bit-letter", "2.1 x 25 1\n" + ONE.replace("0", "x", 1) + "\n0 5\n", 2),
    ("data-too-few", "2.1 x 25 1\n" + LOW + "\n0 1 2\n", 3),
    ("data-too-many", "2.1 x 25 1\n" + ONE + "\n0 1 2\n", 3),
    ("data-empty-line-missing", "2.1 x 25 1\n" + ONE + "\n", 2),
    ("value-float", fap(jaw(0, "1.5")), 3),
    ("value-exponent", fap(jaw(0, "1e5")), 3),
    ("value-hex", fap(jaw(0, "0x10")), 3),
    ("value-underscore", fap(jaw(0, "1_000")), 3),
    ("value-beyond-int64", fap(jaw(0, str(BIG))), 3),
    ("value-below-int64", fap(jaw(0, str(-BIG - 1))), 3),
    ("value-100-digits", fap(jaw(0, "7" * 100)), 3),
    ("value-int64-max", fap(jaw(0, str(BIG - 1))), "parse-ok"),
    ("value-4e18", fap(jaw(0, "4000000000000000000")), "parse-ok"),
    ("value-minus-4e18", fap(jaw(0, "-4000000000000000000"), jaw(1, "4000000000000000000")), "parse-ok"),
    ("value-beyond-coder", fap(jaw(0, "10000000")), "parse-ok"),
    ("frame-number-beyond-int64", fap(jaw(BIG)), 3),
    ("frame-number-negative", fap(jaw(-1)), 3),
    ("frame-number-word", fap(jaw("x")), 3),
    ("frame-numbers-decrease", fap(jaw(3), jaw(2)), 5),
    ("frame-numbers-repeat", fap(jaw(3), jaw(3)), 5),
    ("frame-number-int64-max", fap(jaw(0), jaw(BIG - 1)), "parse-ok"),
    ("frame-number-3e6", fap(jaw(0), jaw(3_000_000)), "parse-ok"),
    ("frame-number-at-limit", fap(jaw(100_000)), "parse-ok"),
    ("viseme-select-15", fap(frame(0, "15 0 0 0", "1" + " 0" * 67)), "parse-ok"),
    ("viseme-blend-200", fap(frame(0, "1 2 200 0", "1" + " 0" * 67)), "parse-ok"),
    ("viseme-def-2", fap(frame(0, "1 2 30 2", "1" + " 0" * 67)), "parse-ok"),
    ("expression-select-7", fap(frame(0, "7 10 0 0 0 0", "0 1" + " 0" * 66)), "parse-ok"),
    ("expression-intensity-negative", fap(frame(0, "1 -1 0 0 0 0", "0 1" + " 0" * 66)), "parse-ok"),
    ("truncated-frames", "2.1 x 25 2\n" + jaw(0), 3),
    ("truncated-mask-only", "2.1 x 25 2\n" + jaw(0) + ONE + "\n", 4),
    ("extra-frames", "2.1 x 25 1\n" + jaw(0) + jaw(1), 4),
    ("binary-garbage", b"2.1 x 25 1\n\xff\xfe\x00\x01", 2),
    ("latin-1-name", "2.1 caf\xe9 25 1\n".encode("latin-1") + jaw(0).encode(), 1),
    ("nul-in-values", fap(jaw(0, "1\x002")), 3),
    ("utf16", fap(jaw(0)).encode("utf-16"), 1),
    ("tabs-and-crlf", fap(jaw(0)).replace(" ", "\t").replace("\n", "\r\n"), "ok"),
    ("bom", b"\xef\xbb\xbf" + fap(jaw(0)).encode(), "ok"),
    ("non-ascii-name", fap(jaw(0), header="2.1 Gesicht-\u00e4\u00f6\u00fc-\u8868\u60c5 25 {n}"), "ok"),
    ("non-ascii-comment", "# r\u00e9sum\u00e9\n" + fap(jaw(0)), "ok"),
    ("ntsc-6-decimals", fap(jaw(0), jaw(1), header="2.1 x 29.970030 {n}"), "ok"),
    ("ntsc-fraction", fap(jaw(0), jaw(1), header="2.1 x 30000/1001 {n}"), "ok"),
    ("fps-29.97", fap(jaw(0), header="2.1 x 29.97 {n}"), "parse-ok"),  # not a rate the stream codes
    ("fps-1000", fap(jaw(0), header="2.1 x 1000 {n}"), "parse-ok"),  # above 255 + 15/16
    ("version-2.0", fap(jaw(0), header="2.0 x 25 {n}"), "ok"),
    ("gaps-in-frame-numbers", fap(jaw(0), jaw(7), jaw(30)), "ok"),
    ("all-faps", fap(frame(0), frame(1)), "ok"),
    ("long-line", fap(jaw(0, "1" * 5000)), 3),
    ("many-tokens", "2.1 x 25 1\n" + ONE + "\n0" + " 1" * 100_000 + "\n", 3),
]


class _Hang(Exception):
    pass


@pytest.fixture
def alarm():
    def ring(*_):
        raise _Hang("no answer within 20 s")

    old = signal.signal(signal.SIGALRM, ring)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _run(capsys, argv) -> tuple[int, str, str]:
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("case, content, where", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("command", ["info", "encode", "encode-dct"])
def test_malformed_fap_is_one_line_naming_file_and_line(tmp_path, capsys, alarm, case, content, where, command):
    src = tmp_path / f"{case}.fap"
    src.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    out = tmp_path / f"{case}.fba"
    argv = {"info": ["info", str(src)], "encode": ["encode", str(src), str(out)],
            "encode-dct": ["encode", "--mode", "dct", "--quant", "4", str(src), str(out)]}[command]
    code, stdout, err = _run(capsys, argv)
    accepted = where == "ok" or (where == "parse-ok" and command == "info")
    if accepted:
        assert code == 0, err
        return
    name = argv[0]
    assert code == 1, (stdout, err)
    assert err.count("\n") == 1 and err.startswith(f"fba {name}: error: "), err
    assert "Traceback" not in err and str(src) in err
    if isinstance(where, int):
        assert f"{src}:{where}:" in err, err
    assert not out.exists()


def test_the_set_is_broad():
    assert len(CASES) >= 70
    assert sum(c[2] == "parse-ok" for c in CASES) >= 15  # encoding refuses what parsing accepts


@pytest.mark.parametrize("case", ["fps-1e400", "value-beyond-int64", "frame-number-int64-max", "frames-10e9"])
def test_the_real_command_prints_no_traceback(tmp_path, case):
    content = dict((c[0], c[1]) for c in CASES)[case]
    src = tmp_path / "x.fap"
    src.write_text(content)
    for argv in (["info", str(src)], ["encode", "--mode", "dct", str(src), str(tmp_path / "x.fba")]):
        r = subprocess.run([sys.executable, "-m", "muscles.cli", *argv], capture_output=True, text=True, timeout=60)
        if r.returncode == 0:
            assert argv[0] == "info"
            continue
        assert r.returncode == 1 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
