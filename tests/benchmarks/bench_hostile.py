"""Hostile FBA streams (issue 17): peak RSS and seconds of decoding them, each case in a fresh process.

    python tests/benchmarks/bench_hostile.py            # all cases
    python tests/benchmarks/bench_hostile.py skip       # cases whose name contains "skip"

The streams:
* skip: one I-plane, then one P-plane whose number_of_frames_to_skip is 1,999,990 (66,684 bytes: the whole
  stream is that one field), the amplification case of the issue;
* empty: 1,999,000 empty P-planes (no FAP masked; 6 bits each, 1.5 MB);
* held66: P-planes of all 66 FAPs 3..68, every difference 0 (the most symbols per byte the syntax allows), 1.5 MB.
Each is run through decode(), decode(fill_skipped=False), `fba info` and `fba decode`; the figures are the child
process's peak RSS (ru_maxrss) and wall seconds. Prints a table; asserts nothing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from codec.arith import encode_segment  # noqa: E402
from codec.bitio import FBA_OBJECT_START_CODE, VISUAL_OBJECT_SEQUENCE_END_CODE, BitWriter  # noqa: E402
from codec.bitstream_syntax import (  # noqa: E402
    MASK_ALL,
    MASK_NONE,
    CoderState,
    IntraParams,
    PlaneHeader,
    write_mask_section,
    write_new_minmax,
    write_plane_header,
)
from codec.faps import N_FAPS  # noqa: E402


def _stream(masked: bool, p_planes: int, skip: int = 0, target_bytes: int | None = None) -> bytes:
    """An I-plane (all of FAPs 3..68 at 0 when ``masked``, else nothing masked), then P-planes holding it."""
    w = BitWriter()
    w.write(FBA_OBJECT_START_CODE, 32)
    mask = [False, False] + [masked] * (N_FAPS - 2)
    params = IntraParams(1, [MASK_NONE] + [MASK_ALL if masked else MASK_NONE] * 9, mask)
    st = CoderState()
    st.begin_intra(params, [None] * 4)
    write_plane_header(w, PlaneHeader(True, frame_rate=(25, 0, 0)))
    write_mask_section(w, params)
    write_new_minmax(w, [None] * 4, mask)
    encode_segment(w, st.intra_models, [-m for m in st.i_min], adapt=False)
    zeros = [-m for m in st.p_min]
    k = 0
    while k < p_planes or (target_bytes and w.bit_length < target_bytes * 8):
        write_plane_header(w, PlaneHeader(False, skip=skip if k == 0 else 0))
        encode_segment(w, st.inter_models, zeros, adapt=True)
        k += 1
    w.start_code(VISUAL_OBJECT_SEQUENCE_END_CODE)
    return w.getvalue()


CHILD = """
import sys, time, resource
sys.path.insert(0, {root!r})
t = time.perf_counter()
how, path = sys.argv[1], sys.argv[2]
status = "ok"
try:
    if how == "decode":
        from codec.bitstream import decode
        n = len(decode(open(path, "rb").read()))
        status = f"ok, {{n}} frames"
    elif how == "decode-gaps":
        from codec.bitstream import decode
        n = len(decode(open(path, "rb").read(), fill_skipped=False))
        status = f"ok, {{n}} frames"
    else:
        from muscles.cli.main import main
        code = main(["info", path] if how == "fba-info" else ["decode", path, path + ".fap"])
        status = "ok" if code == 0 else f"exit {{code}}"
except Exception as e:
    status = f"{{type(e).__name__}}: {{str(e)[:110]}}"
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(f"{{time.perf_counter() - t:.2f}}|{{rss}}|{{status}}")
"""


def main() -> None:
    pattern = sys.argv[1] if len(sys.argv) > 1 else ""
    cases = {
        "skip": lambda: _stream(True, 1, skip=1_999_990),
        "empty": lambda: _stream(False, 1_999_000),
        "held66": lambda: _stream(True, 0, target_bytes=1_500_000),
    }
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} (1/5/15 min)")
    print(f"{'stream':8s} {'bytes':>9s} {'run':12s} {'peak RSS':>9s} {'seconds':>8s} {'KB RSS/B':>8s}  outcome")
    with tempfile.TemporaryDirectory() as tmp:
        for name, make in cases.items():
            if pattern not in name:
                continue
            data = make()
            path = Path(tmp) / f"{name}.fba"
            path.write_bytes(data)
            for how in ("decode", "decode-gaps", "fba-info", "fba-decode"):
                t = time.perf_counter()
                r = subprocess.run([sys.executable, "-c", CHILD.format(root=str(ROOT)), how, str(path)],
                                   capture_output=True, text=True, timeout=600)
                wall = time.perf_counter() - t
                out = (r.stdout.strip().splitlines() or ["?|0|no output " + r.stderr[-200:]])[-1]
                _, rss_text, status = out.split("|", 2)
                rss = int(rss_text)  # KiB: the child's own peak (ru_maxrss)
                if how.startswith("fba") and r.stderr.strip():
                    status += " | stderr: " + r.stderr.strip().splitlines()[-1][:100]
                print(f"{name:8s} {len(data):9d} {how:12s} {rss / 1024:7.0f}MB {wall:8.2f} "
                      f"{rss * 1024 / len(data) / 1024:8.2f}  {status}")


if __name__ == "__main__":
    main()
