"""The 84 FDP feature points (groups 2..11) of ISO/IEC 14496-2 and the FAPU computed from them.

Source: ../shared/spec/mpeg4-fba.md sections 2 and 3. Descriptions marked "M" there are
recalled wording, UNVERIFIED against the ISO text; `FeaturePoint.verified` carries that mark.
"""

from __future__ import annotations

from dataclasses import dataclass

# id|description|C (corroborated) or M (recalled, UNVERIFIED)
_TABLE = """\
2.1|Bottom of the chin|C
2.2|Middle point of inner upper lip contour|C
2.3|Middle point of inner lower lip contour|C
2.4|Left corner of inner lip contour|C
2.5|Right corner of inner lip contour|C
2.6|Midpoint between 2.2 and 2.4 on the inner upper lip contour|C
2.7|Midpoint between 2.2 and 2.5 on the inner upper lip contour|C
2.8|Midpoint between 2.3 and 2.4 on the inner lower lip contour|C
2.9|Midpoint between 2.3 and 2.5 on the inner lower lip contour|C
2.10|Chin boss|C
2.11|Chin left corner|C
2.12|Chin right corner|C
2.13|Left corner of jaw bone|C
2.14|Right corner of jaw bone|C
3.1|Center of upper inner left eyelid|C
3.2|Center of upper inner right eyelid|C
3.3|Center of lower inner left eyelid|C
3.4|Center of lower inner right eyelid|C
3.5|Center of the pupil of left eye|C
3.6|Center of the pupil of right eye|C
3.7|Left corner of left eye|M
3.8|Left corner of right eye|M
3.9|Center of lower outer left eyelid|M
3.10|Center of lower outer right eyelid|M
3.11|Right corner of left eye|M
3.12|Right corner of right eye|M
3.13|Center of upper outer left eyelid|M
3.14|Center of upper outer right eyelid|M
4.1|Right corner of left eyebrow (inner end)|C
4.2|Left corner of right eyebrow (inner end)|C
4.3|Uppermost point of the left eyebrow|C
4.4|Uppermost point of the right eyebrow|C
4.5|Left corner of left eyebrow (outer end)|C
4.6|Right corner of right eyebrow (outer end)|C
5.1|Center of the left cheek|C
5.2|Center of the right cheek|C
5.3|Left cheek bone|C
5.4|Right cheek bone|C
6.1|Tip of the tongue|C
6.2|Center of the tongue body|C
6.3|Left border of the tongue|C
6.4|Right border of the tongue|C
7.1|Top of spine (centre of head rotation)|C
8.1|Middle point of outer upper lip contour|C
8.2|Middle point of outer lower lip contour|C
8.3|Left corner of outer lip contour|C
8.4|Right corner of outer lip contour|C
8.5|Midpoint between 8.3 and 8.1 on outer upper lip contour|C
8.6|Midpoint between 8.4 and 8.1 on outer upper lip contour|C
8.7|Midpoint between 8.3 and 8.2 on outer lower lip contour|C
8.8|Midpoint between 8.4 and 8.2 on outer lower lip contour|C
8.9|Right high point of Cupid's bow|M
8.10|Left high point of Cupid's bow|M
9.1|Left nostril border|C
9.2|Right nostril border|C
9.3|Nose tip|C
9.4|Bottom right edge of nose|C
9.5|Bottom left edge of nose|C
9.6|Right upper edge of nose bone|C
9.7|Left upper edge of nose bone|C
9.8|Top of the upper teeth|M
9.9|Bottom of the lower teeth|M
9.10|Bottom of the upper teeth|M
9.11|Top of the lower teeth|M
9.12|Middle lower edge of nose bone (or nose bump)|C
9.13|Left lower edge of nose bone|C
9.14|Right lower edge of nose bone|C
9.15|Bottom middle edge of nose|C
10.1|Top of left ear|C
10.2|Top of right ear|C
10.3|Back of left ear|C
10.4|Back of right ear|C
10.5|Bottom of left ear lobe|M
10.6|Bottom of right ear lobe|M
10.7|Lower contact point between left lobe and face|M
10.8|Lower contact point between right lobe and face|M
10.9|Upper contact point between left ear and face|M
10.10|Upper contact point between right ear and face|M
11.1|Middle border between hair and forehead|C
11.2|Right border between hair and forehead|C
11.3|Left border between hair and forehead|C
11.4|Top of skull|C
11.5|Hair thickness over 11.4|M
11.6|Back of skull|M
"""


@dataclass(frozen=True)
class FeaturePoint:
    id: str  # "2.1" ... "11.6"
    description: str
    verified: bool

    @property
    def group(self) -> int:
        return int(self.id.split(".")[0])

    @property
    def index(self) -> int:
        return int(self.id.split(".")[1])


FEATURE_POINTS: tuple[FeaturePoint, ...] = tuple(
    FeaturePoint(i, d, v == "C") for i, d, v in (line.split("|") for line in _TABLE.strip().splitlines())
)
FEATURE_POINT_IDS: tuple[str, ...] = tuple(p.id for p in FEATURE_POINTS)
_BY_ID = {p.id: p for p in FEATURE_POINTS}
assert len(FEATURE_POINTS) == 84


def feature_point(fp_id: str) -> FeaturePoint:
    try:
        return _BY_ID[fp_id]
    except KeyError:
        raise KeyError(f"no feature point {fp_id!r} (ids are 2.1 .. 11.6)") from None


def sort_key(fp_id: str) -> tuple[int, int]:
    """Numeric order: 2.2 before 2.10."""
    g, i = fp_id.split(".")
    return int(g), int(i)
