"""The 68 facial animation parameters (FAPs) of ISO/IEC 14496-2, as one data-driven table.

Source: ../shared/spec/mpeg4-fba.md section 1 (names from visage/VREng/Greta, units and
directions from the Cal3D FDP table, QP steps and default ranges from the visage codec).
The last column keeps the spec's uncertainty notes next to the values they concern; notes
that say "uncertain" are UNVERIFIED against the ISO text.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_FAPS = 68

#: Unit vectors for the "+dir" column, in the standard's axes (+x = the face's own left,
#: +y = up, +z = out of the face). "growing" (pupil dilation) and "concave upward"
#: (tongue roll) are not translations: they get a zero vector and are handled as scalars.
DIRECTIONS: dict[str, tuple[float, float, float]] = {
    "left": (1.0, 0.0, 0.0),
    "right": (-1.0, 0.0, 0.0),
    "up": (0.0, 1.0, 0.0),
    "down": (0.0, -1.0, 0.0),
    "forward": (0.0, 0.0, 1.0),
    "growing": (0.0, 0.0, 0.0),
    "concave upward": (0.0, 0.0, 0.0),
}

FAPU_KINDS = ("ES", "ENS", "MNS", "MW", "IRISD", "AU")

# number|name|FAPU|U/B|+dir|group|feature point|QP|I range|P range|description|notes
_TABLE = """\
1|viseme|-|-|-|1|-|1|14|14|High level: viseme_select1/2 (0..14), viseme_blend (0..63), viseme_def|see spec 5.6; ranges are the select ranges (blend 0..63)
2|expression|-|-|-|1|-|1|6|6|High level: expression_select1/2 (0..6), intensity1/2 (0..63), init_face, expression_def|see spec 5.6; ranges are the select ranges (intensity 0..63)
3|open_jaw|MNS|U|down|2|2.1|4|1080|360|Vertical jaw displacement (does not affect mouth opening)|U: standard I-range believed to be 0..+1080 (Greta editor 0..1080); visage decoder default uses ±1080
4|lower_t_midlip|MNS|B|down|2|2.2|2|600|180|Vertical top middle inner lip displacement|
5|raise_b_midlip|MNS|B|up|2|2.3|2|1860|600|Vertical bottom middle inner lip displacement|
6|stretch_l_cornerlip|MW|B|left|2|2.4|2|600|180|Horizontal displacement of left inner lip corner|
7|stretch_r_cornerlip|MW|B|right|2|2.5|2|600|180|Horizontal displacement of right inner lip corner|
8|lower_t_lip_lm|MNS|B|down|2|2.6|2|600|180|Vertical displacement of midpoint between left corner and middle of top inner lip|
9|lower_t_lip_rm|MNS|B|down|2|2.7|2|600|180|Vertical displacement of midpoint between right corner and middle of top inner lip|
10|raise_b_lip_lm|MNS|B|up|2|2.8|2|1860|600|Vertical displacement of midpoint between left corner and middle of bottom inner lip|
11|raise_b_lip_rm|MNS|B|up|2|2.9|2|1860|600|Vertical displacement of midpoint between right corner and middle of bottom inner lip|
12|raise_l_cornerlip|MNS|B|up|2|2.4|2|600|180|Vertical displacement of left inner lip corner|
13|raise_r_cornerlip|MNS|B|up|2|2.5|2|600|180|Vertical displacement of right inner lip corner|
14|thrust_jaw|MNS|U|forward|2|2.1|1|600|180|Depth displacement of jaw|U: standard I-range believed to be 0..+600 (Greta editor 0..600); visage decoder default uses ±600
15|shift_jaw|MW|B|right|2|2.1|1|1080|360|Side to side displacement of jaw|
16|push_b_lip|MNS|B|forward|2|2.3|1|1080|360|Depth displacement of bottom middle lip|
17|push_t_lip|MNS|B|forward|2|2.2|1|1080|360|Depth displacement of top middle lip|
18|depress_chin|MNS|B|up|2|2.10|1|420|180|Upward and compressing movement of the chin (like in sadness)|
19|close_t_l_eyelid|IRISD|B|down|3|3.1|1|1080|600|Vertical displacement of top left eyelid|Xface FapFile.cpp scales this by MNS (bug; should be IRISD)
20|close_t_r_eyelid|IRISD|B|down|3|3.2|1|1080|600|Vertical displacement of top right eyelid|
21|close_b_l_eyelid|IRISD|B|up|3|3.3|1|600|240|Vertical displacement of bottom left eyelid|
22|close_b_r_eyelid|IRISD|B|up|3|3.4|1|600|240|Vertical displacement of bottom right eyelid|
23|yaw_l_eyeball|AU|B|left|3|3.5|128|1200|420|Horizontal orientation of left eyeball|Greta editor slider ±153600 (=1200×128) AU; feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
24|yaw_r_eyeball|AU|B|left|3|3.6|128|1200|420|Horizontal orientation of right eyeball|Greta editor slider ±153600 (=1200×128) AU; feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
25|pitch_l_eyeball|AU|B|down|3|3.5|128|900|300|Vertical orientation of left eyeball|Greta editor slider ±115200 (=900×128) AU; feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
26|pitch_r_eyeball|AU|B|down|3|3.6|128|900|300|Vertical orientation of right eyeball|Greta editor slider ±115200 (=900×128) AU; feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
27|thrust_l_eyeball|ES|B|forward|3|3.5|1|600|180|Depth displacement of left eyeball|feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
28|thrust_r_eyeball|ES|B|forward|3|3.6|1|600|180|Depth displacement of right eyeball|feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
29|dilate_l_pupil|IRISD|B|growing|3|3.5|1|420|120|Dilation of left pupil|
30|dilate_r_pupil|IRISD|B|growing|3|3.6|1|420|120|Dilation of right pupil|
31|raise_l_i_eyebrow|ENS|B|up|4|4.1|2|900|360|Vertical displacement of left inner eyebrow|
32|raise_r_i_eyebrow|ENS|B|up|4|4.2|2|900|360|Vertical displacement of right inner eyebrow|
33|raise_l_m_eyebrow|ENS|B|up|4|4.3|2|900|360|Vertical displacement of left middle eyebrow|
34|raise_r_m_eyebrow|ENS|B|up|4|4.4|2|900|360|Vertical displacement of right middle eyebrow|
35|raise_l_o_eyebrow|ENS|B|up|4|4.5|2|900|360|Vertical displacement of left outer eyebrow|
36|raise_r_o_eyebrow|ENS|B|up|4|4.6|2|900|360|Vertical displacement of right outer eyebrow|
37|squeeze_l_eyebrow|ES|B|right|4|4.1|1|900|300|Horizontal displacement of left eyebrow|
38|squeeze_r_eyebrow|ES|B|left|4|4.2|1|900|300|Horizontal displacement of right eyebrow|
39|puff_l_cheek|ES|B|left|5|5.1|2|900|300|Horizontal displacement of left cheek|
40|puff_r_cheek|ES|B|right|5|5.2|2|900|300|Horizontal displacement of right cheek|
41|lift_l_cheek|ENS|U|up|5|5.3|2|600|180|Vertical displacement of left cheek|Greta editor uses ±900; visage ±600 – uncertain
42|lift_r_cheek|ENS|U|up|5|5.4|2|600|180|Vertical displacement of right cheek|Greta editor uses ±900; visage ±600 – uncertain
43|shift_tongue_tip|MW|B|right|6|6.1|1|1080|420|Horizontal displacement of tongue tip|
44|raise_tongue_tip|MNS|B|up|6|6.1|1|1080|420|Vertical displacement of tongue tip|
45|thrust_tongue_tip|MW|B|forward|6|6.1|1|1080|420|Depth displacement of tongue tip|
46|raise_tongue|MNS|B|up|6|6.2|1|1080|420|Vertical displacement of tongue|
47|tongue_roll|AU|U|concave upward|6|6.3|512|1080|420|Rolling of the tongue into U shape|Greta editor ±300; visage decoder ±1080 – uncertain; feature point 6.3 (Cal3D) or 6.3 and 6.4 (Greta)
48|head_pitch|AU|B|down|7|7.1|170|1860|600|Head pitch angle from top of spine|feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
49|head_yaw|AU|B|left|7|7.1|170|1860|600|Head yaw angle from top of spine|feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
50|head_roll|AU|B|right|7|7.1|170|1860|600|Head roll angle from top of spine|feature point from Cal3D/Greta; the standard table probably says 'na' (uncertain)
51|lower_t_midlip_o|MNS|B|down|8|8.1|2|600|180|Vertical top middle outer lip displacement|
52|raise_b_midlip_o|MNS|B|up|8|8.2|2|1860|600|Vertical bottom middle outer lip displacement|
53|stretch_l_cornerlip_o|MW|B|left|8|8.3|2|600|180|Horizontal displacement of left outer lip corner|
54|stretch_r_cornerlip_o|MW|B|right|8|8.4|2|600|180|Horizontal displacement of right outer lip corner|
55|lower_t_lip_lm_o|MNS|B|down|8|8.5|2|600|180|Vertical displacement of midpoint between left corner and middle of top outer lip|
56|lower_t_lip_rm_o|MNS|B|down|8|8.6|2|600|180|Vertical displacement of midpoint between right corner and middle of top outer lip|
57|raise_b_lip_lm_o|MNS|B|up|8|8.7|2|1860|600|Vertical displacement of midpoint between left corner and middle of bottom outer lip|
58|raise_b_lip_rm_o|MNS|B|up|8|8.8|2|1860|600|Vertical displacement of midpoint between right corner and middle of bottom outer lip|
59|raise_l_cornerlip_o|MNS|B|up|8|8.3|2|600|180|Vertical displacement of left outer lip corner|
60|raise_r_cornerlip_o|MNS|B|up|8|8.4|2|600|180|Vertical displacement of right outer lip corner|
61|stretch_l_nose|ENS|B|left|9|9.1|1|540|120|Horizontal displacement of left side of nose|
62|stretch_r_nose|ENS|B|right|9|9.2|1|540|120|Horizontal displacement of right side of nose|
63|raise_nose|ENS|B|up|9|9.3|1|680|180|Vertical displacement of nose tip|
64|bend_nose|ENS|B|right|9|9.3|1|900|180|Horizontal displacement of nose tip|
65|raise_l_ear|ENS|B|up|10|10.1|1|900|240|Vertical displacement of left ear|
66|raise_r_ear|ENS|B|up|10|10.2|1|900|240|Vertical displacement of right ear|
67|pull_l_ear|ENS|B|left|10|10.3|1|900|300|Horizontal displacement of left ear|
68|pull_r_ear|ENS|B|right|10|10.4|1|900|300|Horizontal displacement of right ear|
"""


@dataclass(frozen=True)
class Fap:
    """One row of the FAP table. Ranges are in quantised units at fap_quant = 1."""

    number: int
    name: str
    unit: str  # FAPU kind, "-" for the high-level FAPs 1 and 2
    bidirectional: bool
    direction_name: str
    group: int
    feature_point: str | None
    qp: int
    i_range: int
    p_range: int
    description: str
    notes: str

    @property
    def index(self) -> int:
        """0-based position in a FAP vector (FAP 1 is index 0)."""
        return self.number - 1

    @property
    def direction(self) -> np.ndarray:
        return np.array(DIRECTIONS.get(self.direction_name, (0.0, 0.0, 0.0)))

    @property
    def is_high_level(self) -> bool:
        return self.number <= 2

    @property
    def is_rotation(self) -> bool:
        return self.unit == "AU"

    @property
    def max_value(self) -> int:
        """Largest |value| in FAPU that the default intra range covers at fap_quant 1."""
        return self.i_range * self.qp

    @property
    def min_value(self) -> int:
        """Smallest value of the standard slider range (0 for unidirectional FAPs)."""
        return 0 if not self.bidirectional and not self.is_high_level else -self.max_value

    @property
    def accepted_range(self) -> tuple[int, int]:
        """(lowest, highest) value in FAPU that the program accepts and poses: the standard's range unless
        `DECODER_RANGES` widens it to what a real decoder accepts."""
        return DECODER_RANGES.get(self.number, (self.min_value, self.max_value))


#: Where a real decoder accepts more than the table's (believed) standard range. thrust_jaw: the table has
#: it unidirectional, 0..600 (the Greta editor's range; the standard's I-range is believed to be that:
#: UNVERIFIED); the visage decoder accepts ±600, and a real jaw that opens also goes back (ICT-FaceKit's
#: jawOpen moves 2.1 28 mm down and 29 mm back). `validate` still flags such values as outside the standard's.
DECODER_RANGES = {14: (-600, 600)}


def _parse(text: str) -> tuple[Fap, ...]:
    rows = []
    for line in text.strip().splitlines():
        num, name, unit, ub, d, grp, fp, qp, ir, pr, desc, notes = line.split("|")
        rows.append(
            Fap(
                number=int(num),
                name=name,
                unit=unit,
                bidirectional=ub != "U",
                direction_name=d,
                group=int(grp),
                feature_point=None if fp == "-" else fp,
                qp=int(qp),
                i_range=int(ir),
                p_range=int(pr),
                description=desc,
                notes=notes,
            )
        )
    return tuple(rows)


FAPS: tuple[Fap, ...] = _parse(_TABLE)
assert len(FAPS) == N_FAPS and [f.number for f in FAPS] == list(range(1, N_FAPS + 1))

_BY_NAME = {f.name: f for f in FAPS}
#: BIFS spellings of a few fields (spec section 1), accepted as aliases.
_ALIASES = {
    "stretch_l_corner": 6,
    "stretch_r_corner": 7,
    "lower_b_lip_lm": 10,
    "lower_b_lip_rm": 11,
}


def fap(key: int | str) -> Fap:
    """Look a FAP up by number (1..68) or name (`open_jaw`); KeyError names what was asked."""
    if isinstance(key, str):
        if key.isdigit():
            key = int(key)
        elif key in _BY_NAME:
            return _BY_NAME[key]
        elif key in _ALIASES:
            return FAPS[_ALIASES[key] - 1]
        else:
            raise KeyError(f"no FAP named {key!r}")
    if not 1 <= key <= N_FAPS:
        raise KeyError(f"no FAP number {key} (FAPs are 1..{N_FAPS})")
    return FAPS[key - 1]


def fap_number(name: str) -> int:
    return fap(name).number


def fap_name(number: int) -> str:
    return fap(number).name


#: Per-FAP arrays for vectorised code (index 0..67 = FAP 1..68).
QP = np.array([f.qp for f in FAPS], dtype=np.int64)
I_RANGE = np.array([f.i_range for f in FAPS], dtype=np.int64)
P_RANGE = np.array([f.p_range for f in FAPS], dtype=np.int64)
DIRECTION = np.array([f.direction for f in FAPS])


@dataclass(frozen=True)
class FapGroup:
    number: int
    title: str
    first: int  # first FAP number
    last: int  # last FAP number (inclusive)

    @property
    def faps(self) -> tuple[Fap, ...]:
        return FAPS[self.first - 1 : self.last]

    @property
    def size(self) -> int:
        return self.last - self.first + 1


#: The 10 FAP groups (spec section 4); titles are the standard's wording as recalled (UNVERIFIED).
GROUPS: tuple[FapGroup, ...] = (
    FapGroup(1, "visemes and expressions", 1, 2),
    FapGroup(2, "jaw, chin, inner lowerlip, cornerlips, midlip", 3, 18),
    FapGroup(3, "eyeballs, pupils, eyelids", 19, 30),
    FapGroup(4, "eyebrow", 31, 38),
    FapGroup(5, "cheeks", 39, 42),
    FapGroup(6, "tongue", 43, 47),
    FapGroup(7, "head rotation", 48, 50),
    FapGroup(8, "outer lip positions", 51, 60),
    FapGroup(9, "nose", 61, 64),
    FapGroup(10, "ears", 65, 68),
)
assert all(f.group == g.number for g in GROUPS for f in g.faps)

#: 0-based index of each group's first FAP, plus the end (visage `mask_index`).
GROUP_BOUNDS = tuple(g.first - 1 for g in GROUPS) + (N_FAPS,)


def group_of(number: int) -> FapGroup:
    return GROUPS[fap(number).group - 1]


def twin(number: int) -> int | None:
    """The left/right counterpart of a FAP (`raise_l_i_eyebrow` <-> `raise_r_i_eyebrow`), or None."""
    name = fap(number).name
    for a, b in (("_l_", "_r_"), ("_l", "_r"), ("_lm", "_rm")):
        for x, y in ((a, b), (b, a)):
            if x in name + "_":
                other = (name + "_").replace(x, y, 1).rstrip("_")
                if other in _BY_NAME and other != name:
                    return _BY_NAME[other].number
    return None


def fap_vector(values: "dict[str, float]") -> np.ndarray:
    """A 68-FAP vector (float, FAPU) with the named FAPs set and every other one 0."""
    v = np.zeros(N_FAPS)
    for name, x in values.items():
        v[fap(name).index] = x
    return v


def low_level_values(mapping: object, where: str) -> dict[int, int]:
    """A pose as files store it, {FAP name or number: integer value} for FAPs 3..68, as {FAP number: value}.

    The one check of that form for every file that holds poses (editor projects, photo faces); the
    ValueError names the place as `where.key`.
    """
    if not isinstance(mapping, dict):
        raise ValueError(f"{where}: expected an object of FAP name -> value")
    out: dict[int, int] = {}
    for key, v in mapping.items():
        try:
            f = fap(key)
        except KeyError as e:
            raise ValueError(f"{where}.{key}: {e.args[0]}") from None
        if f.is_high_level:
            raise ValueError(f"{where}.{key}: a pose holds low-level FAPs 3..68; FAPs 1 and 2 have fields of their own")
        if not isinstance(v, int) or isinstance(v, bool):
            raise ValueError(f"{where}.{key}: expected an integer FAP value, got {v!r}")
        out[f.number] = v
    return out
