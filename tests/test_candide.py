"""CANDIDE-3 .wfm loader, on a small synthetic file written the way the format is laid out."""

from __future__ import annotations

import numpy as np
import pytest

from muscles.faces.candide import CandideError, parse_wfm, read_wfm


def grid(n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    v = np.c_[xs.ravel(), ys.ravel(), 0.1 * (1 - xs.ravel() ** 2)]
    tris = []
    for r in range(n - 1):
        for c in range(n - 1):
            a = r * n + c
            tris += [(a, a + 1, a + n), (a + 1, a + n + 1, a + n)]
    return v, np.array(tris)


def wfm_text(v: np.ndarray, t: np.ndarray, *, feature_points: bool = True) -> str:
    out = ["# CANDIDE-3 style test model (synthetic)", "", "# VERTEX LIST:", str(len(v))]
    out += [f"{x:.6f} {y:.6f} {z:.6f}" for x, y, z in v]
    out += ["", "# FACE LIST:", str(len(t))] + [f"{a} {b} {c}" for a, b, c in t]
    out += ["", "# ANIMATION UNITS LIST:", "2",
            "# AUV0 Upper lip raiser (AU10)", "2", "1 0.0 0.1 0.0", "2 0.0 0.1 0.0",
            "", "# AUV1 Jaw drop (AU26/27)", "# a second comment line", "1", "13 0.0 -0.2 0.0"]
    out += ["", "# SHAPE UNITS LIST:", "1", "# Head height", "2", "0 0.0 -0.5 0.0", "15 0.0 0.5 0.0"]
    out += ["", "# ANIMATION PARAMETERS:", "1", "1 0.5"]
    out += ["", "# SHAPE PARAMETERS:", "1", "0 0.2"]
    out += ["", "# TEXTURE:", "3", "0 0.0 1.0", "3 1.0 1.0", "15 1.0 0.0", "face.bmp"]
    out += ["", "# GLOBAL MOTION:", "0 0 0", "1 1 1", "0 0 0"]
    if feature_points:
        out += ["", "# FEATURE POINTS:", "2", "5 3.5", "6 3.6"]
    out += ["", "# END OF FILE", "garbage after the end is ignored"]
    return "\n".join(out) + "\n"


def test_reads_every_section(tmp_path):
    v, t = grid()
    path = tmp_path / "model.wfm"
    path.write_text(wfm_text(v, t))
    m = read_wfm(path)
    np.testing.assert_allclose(m.vertices, v, atol=1e-6)
    np.testing.assert_array_equal(m.triangles, t)
    assert [u.name for u in m.animation_units] == ["AUV0 Upper lip raiser (AU10)", "AUV1 Jaw drop (AU26/27)"]
    assert m.animation_units[1].vertices.tolist() == [13]
    assert m.shape_units[0].name == "Head height"
    assert m.animation_params == {1: 0.5} and m.shape_params == {0: 0.2}
    assert m.texture_file == "face.bmp"
    np.testing.assert_array_equal(m.texcoords[3], [1.0, 1.0])
    assert np.isnan(m.texcoords[1]).all()
    np.testing.assert_array_equal(m.global_motion, [[0, 0, 0], [1, 1, 1], [0, 0, 0]])
    assert m.feature_points == {"3.5": 5, "3.6": 6}


def test_shaped_applies_shape_and_animation_parameters():
    v, t = grid()
    m = parse_wfm(wfm_text(v, t))
    s = m.shaped()
    assert s[0, 1] == pytest.approx(v[0, 1] - 0.5 * 0.2, abs=1e-6)
    assert s[15, 1] == pytest.approx(v[15, 1] + 0.5 * 0.2, abs=1e-6)
    np.testing.assert_allclose(np.delete(s, [0, 15], 0), np.delete(m.vertices, [0, 15], 0))
    a = m.shaped(animate=True)
    assert a[13, 1] == pytest.approx(s[13, 1] - 0.2 * 0.5, abs=1e-6)  # AU 1 at 0.5
    np.testing.assert_array_equal(a[1], s[1])  # AU 0 has no parameter


def test_minimal_file_has_only_vertices_and_faces():
    m = parse_wfm("# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n# FACE LIST:\n1\n0 1 2\n")
    assert m.triangles.tolist() == [[0, 1, 2]]
    assert m.feature_points == {} and m.texcoords is None and m.animation_units == []


@pytest.mark.parametrize(
    ("edit", "pattern"),
    [
        (lambda s: s.replace("# FACE LIST:", "# FACES:"), r"m\.wfm: no # FACE LIST: section"),
        (lambda s: s.replace("0 1 2\n", "0 1 7\n"), r"m\.wfm:8: FACE LIST: vertex 7 out of range 0\.\.2"),
        (lambda s: s.replace("1 0 0\n", "1 zero 0\n"),
         r"m\.wfm:4: VERTEX LIST: expected 'x y z', 'zero' is not a number"),
        (lambda s: s.replace("# VERTEX LIST:\n3", "# VERTEX LIST:\n4"),
         r"m\.wfm:5: VERTEX LIST: the section ends where 'x y z' was expected"),
        (lambda s: s + "# FEATURE POINTS:\n1\n2 12.1\n", r"m\.wfm:11: FEATURE POINTS: unknown feature point '12\.1'"),
        (lambda s: s + "# FEATURE POINTS:\n1\n9 3.5\n", r"m\.wfm:11: FEATURE POINTS: vertex 9 out of range"),
        (lambda s: s + "# SHAPE UNITS LIST:\n1\n# Width\n1\n5 1 0 0\n",
         r"m\.wfm:13: SHAPE UNITS LIST: shape unit 0: vertex 5"),
    ],
)
def test_errors_name_file_and_line(edit, pattern):
    base = "# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n# FACE LIST:\n1\n0 1 2\n"
    with pytest.raises(CandideError, match=pattern):
        parse_wfm(edit(base), "m.wfm")
