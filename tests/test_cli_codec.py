"""`fba encode` / `fba decode`: interoperability warnings, --robust, and what a resync reports (issue 17)."""

from __future__ import annotations

import numpy as np

from codec.bitstream import decode_full
from codec.dct.synthetic import synthetic
from codec.fapfile import write_fap
from muscles.cli.main import main


def _encode(tmp_path, capsys, seq, *args):
    src = tmp_path / "in.fap"
    out = tmp_path / "out.fba"
    write_fap(seq, src)
    code = main(["encode", str(src), str(out), *args])
    cap = capsys.readouterr()
    return code, out, cap


def test_auto_choosing_dct_warns_that_only_fba_studio_decodes_it(tmp_path, capsys):
    seq = synthetic("smooth", 96, seed=3)
    code, out, cap = _encode(tmp_path, capsys, seq, "--mode", "auto", "--quant", "4")
    assert code == 0
    assert decode_full(out.read_bytes(), collect=True).coding_types[0] == 1  # DCT was chosen here
    assert "warning" in cap.err and "only FBA Studio decodes it" in cap.err and str(out) in cap.err
    code, out, cap = _encode(tmp_path, capsys, seq, "--quant", "4")  # predictive, the default: no warning
    assert code == 0 and cap.err == ""


def test_help_says_one_bit_error_loses_the_rest_without_start_codes(capsys):
    try:
        main(["encode", "--help"])
    except SystemExit:
        pass
    text = " ".join(capsys.readouterr().out.split())
    assert "one bit error loses everything after it" in text and "--robust" in text


def test_robust_puts_a_start_code_and_time_code_every_second(tmp_path, capsys):
    seq = synthetic("speech", 100, seed=1)
    seq.fps = 25
    code, out, cap = _encode(tmp_path, capsys, seq, "--robust")
    data = out.read_bytes()
    starts = [i for i in range(len(data) - 3) if data[i:i + 4] == b"\x00\x00\x01\xbb"]
    assert code == 0 and len(starts) == 4  # frames 0, 25, 50, 75
    # wreck the second second: decoding resumes at frame 50, in its place, and says how many frames were lost
    buf = bytearray(data)
    for i in range(starts[1] + 10, starts[1] + 40):
        buf[i] ^= 0x5A
    bad = tmp_path / "bad.fba"
    bad.write_bytes(bytes(buf))
    assert main(["decode", "--resync", str(bad), str(tmp_path / "back.fap")]) == 0
    cap = capsys.readouterr()
    res = decode_full(bytes(buf), resync=True)
    assert len(res.sequence) == 100 and res.events[0].resumed_frame == 50
    lost = res.frames_lost
    assert 20 <= lost <= 25
    assert f"{lost} frames lost" in cap.out and "resync" in cap.err and "bytes skipped" in cap.err
    assert np.array_equal(res.sequence.frame_numbers, np.arange(100))


def test_encode_errors_name_the_file(tmp_path, capsys):
    seq = synthetic("speech", 5, seed=1)
    seq.mask[:, 22] = True
    seq.values[:, 22] = 10_000  # head/eye rotation beyond what fap_quant 0 can code
    code, _, cap = _encode(tmp_path, capsys, seq, "--quant", "0")
    assert code == 1 and cap.err.count("\n") == 1
    assert cap.err.startswith(f"fba encode: error: {tmp_path / 'in.fap'}: frame 0:")
