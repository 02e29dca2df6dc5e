"""Feature-point files: both forms read the same, round-trip, and bad input names file and line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codec.fdp import FEATURE_POINT_IDS
from muscles.faces.featurefile import (
    FeatureFileError,
    FeaturePoints,
    format_json,
    format_text,
    parse_json,
    parse_text,
    read_feature_points,
    write_feature_points,
)

TEXT = """\
# a comment line
2.1 0.0 -72.5 12.0
3.5 vertex 812   # trailing comment

8.3 25 -40 10
"""


def test_text_form_reads_coords_and_vertices_with_lines():
    pts = parse_text(TEXT, "f.txt")
    assert pts.ids() == ["2.1", "3.5", "8.3"]
    np.testing.assert_array_equal(pts.coords["2.1"], [0.0, -72.5, 12.0])
    assert pts.vertices == {"3.5": 812}
    assert pts.lines == {"2.1": 2, "3.5": 3, "8.3": 5}
    assert pts.where("8.3") == "f.txt:5"


@pytest.mark.parametrize("form", ["json", "text"])
def test_round_trip_both_forms(tmp_path, form):
    pts = parse_text(TEXT, "f.txt")
    pts.coords["9.15"] = np.array([0.1234567890123, -1e-7, 3.0])
    out = tmp_path / ("p.json" if form == "json" else "p.txt")
    write_feature_points(out, pts)
    back = read_feature_points(out)
    assert back.ids() == pts.ids()
    assert back.vertices == pts.vertices
    for k, v in pts.coords.items():
        np.testing.assert_array_equal(back.coords[k], v)  # exact: repr of floats round-trips


def test_json_form_is_versioned(tmp_path):
    pts = FeaturePoints.from_coords({"2.1": (0, 1, 2)})
    out = tmp_path / "p.json"
    write_feature_points(out, pts)
    doc = json.loads(out.read_text())
    assert doc["format"] == "fba-feature-points" and doc["version"] == 1
    doc["version"] = 99
    out.write_text(json.dumps(doc))
    with pytest.raises(FeatureFileError, match=r"p\.json: unsupported version 99"):
        read_feature_points(out)


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("2.1 0 0 0\n12.7 1 2 3\n", r"f\.txt:2: unknown feature point '12\.7'"),
        ("2.1 0 0\n", r"f\.txt:1: point 2\.1: expected 'group\.index x y z'"),
        ("\n\n2.1 0 zero 0\n", r"f\.txt:3: point 2\.1: coordinates must be numbers"),
        ("2.1 0 nan 0\n", r"f\.txt:1: point 2\.1: coordinates must be finite"),
        ("2.1 0 0 0\n2.1 1 1 1\n", r"f\.txt:2: point 2\.1 given twice \(first on line 1\)"),
        ("3.5 vertex -4\n", r"f\.txt:1: point 3\.5: vertex id must be >= 0"),
        ("3.5 vertex 4.5\n", r"f\.txt:1: point 3\.5: vertex id must be an integer"),
        ("# nothing\n", r"f\.txt: no feature points"),
    ],
)
def test_text_errors_name_file_and_line(text, pattern):
    with pytest.raises(FeatureFileError, match=pattern):
        parse_text(text, "f.txt")


@pytest.mark.parametrize(
    ("doc", "pattern"),
    [
        ('{"format": "fba-feature-points", "version": 1,\n "points": {"2.1": [0, 0]', r"f\.json:2: not valid JSON"),
        ('{"format": "other", "version": 1, "points": {}}', r"format: must be 'fba-feature-points'"),
        ('{"format": "fba-feature-points", "version": 1, "points": {"2.1": [0, 1]}}',
         r"f\.json, point 2\.1: expected \[x, y, z\], got 2 numbers"),
        ('{"format": "fba-feature-points", "version": 1, "points": {"2.1": {"vertex": true}}}',
         r"f\.json, point 2\.1: point 2\.1: vertex id must be an integer"),
        ('{"format": "fba-feature-points", "version": 1, "points": {"1.1": [0, 1, 2]}}',
         r"f\.json, point 1\.1: unknown feature point"),
        ('{"format": "fba-feature-points", "version": 1, "points": {}}', r"'points' must be a non-empty object"),
    ],
)
def test_json_errors_name_file_and_point(doc, pattern):
    with pytest.raises(FeatureFileError, match=pattern):
        parse_json(doc, "f.json")


def test_json_is_recognised_by_content_not_extension(tmp_path):
    out = tmp_path / "points.fdp"
    out.write_text('{"format": "fba-feature-points", "version": 1, "points": {"3.6": {"vertex": 3}}}')
    assert read_feature_points(out).vertices == {"3.6": 3}

_coord = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)


@settings(max_examples=40, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(FEATURE_POINT_IDS),
        st.one_of(st.tuples(_coord, _coord, _coord), st.integers(min_value=0, max_value=10**7)),
        min_size=1,
    ),
    st.sampled_from(["json", "text"]),
)
def test_any_points_round_trip_exactly(points, form):
    pts = FeaturePoints(path="p")
    for k, v in points.items():
        if isinstance(v, int):
            pts.vertices[k] = v
        else:
            pts.coords[k] = np.array(v)
    text = format_json(pts) if form == "json" else format_text(pts)
    back = parse_json(text, "p") if form == "json" else parse_text(text, "p")
    assert back.vertices == pts.vertices
    assert set(back.coords) == set(pts.coords)
    for k, v in pts.coords.items():
        np.testing.assert_array_equal(back.coords[k], v)
