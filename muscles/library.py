"""The source of the default viseme and expression libraries (assets/library/*.json).

The standard defines visemes and expressions only in words (../shared/spec/mpeg4-fba.md §7); these FAP
vectors are this project's own, written as a few mouth, brow and eye gestures so that they stay symmetric
and consistent between the inner and outer lip contours. Values are in FAPU. Each was checked by rendering
it (docs/img/contact_sheet.png) against its textual definition. Regenerate the JSON with
``python -m muscles.library``.
"""

from __future__ import annotations

from codec.faps import fap_vector
from muscles.resolve import LIBRARY_DIR, Library


def _mouth(
    jaw: float = 0,
    upper: float = 0,
    lower: float = 0,
    wide: float = 0,
    corners_up: float = 0,
    push: float = 0,
    push_upper: float | None = None,
) -> dict[str, float]:
    """A symmetric mouth gesture. upper > 0 lowers the upper lip, lower > 0 raises the lower lip (closing the
    mouth against the jaw); wide > 0 widens the corners; corners_up raises them; push protrudes the lips."""
    out: dict[str, float] = {}
    if jaw:
        out["open_jaw"] = jaw
    for inner, outer in (("lower_t_midlip", "lower_t_midlip_o"),):
        out[inner] = out[outer] = upper
    for n in ("lower_t_lip_lm", "lower_t_lip_rm", "lower_t_lip_lm_o", "lower_t_lip_rm_o"):
        out[n] = upper * 0.85
    for n in ("raise_b_midlip", "raise_b_midlip_o"):
        out[n] = lower
    for n in ("raise_b_lip_lm", "raise_b_lip_rm", "raise_b_lip_lm_o", "raise_b_lip_rm_o"):
        out[n] = lower * 0.85
    for n in ("stretch_l_cornerlip", "stretch_r_cornerlip", "stretch_l_cornerlip_o", "stretch_r_cornerlip_o"):
        out[n] = wide
    for n in ("raise_l_cornerlip", "raise_r_cornerlip", "raise_l_cornerlip_o", "raise_r_cornerlip_o"):
        out[n] = corners_up
    if push:
        out["push_b_lip"] = push
        out["push_t_lip"] = push if push_upper is None else push_upper
    return {k: v for k, v in out.items() if v}


def _both(left: str, value: float) -> dict[str, float]:
    right = left.replace("_l_", "_r_").replace("_l", "_r") if "_l_" in left else left
    return {left: value, right: value}


VISEMES: dict[int, dict[str, float]] = {
    1: _mouth(upper=60, lower=90, push=-40, wide=-20),  # PP: lips pressed together
    2: {**_mouth(jaw=120, upper=-60, lower=260, push=-160, push_upper=40)},  # FF: lower lip under the upper teeth
    3: {**_mouth(jaw=220, upper=-40, lower=-40), "thrust_tongue_tip": 260, "raise_tongue_tip": 120},  # TH
    4: {**_mouth(jaw=200, upper=-40, lower=-30, wide=30), "raise_tongue_tip": 420},  # DD: tongue to the ridge
    5: {**_mouth(jaw=280, upper=-30, lower=-20, wide=30), "raise_tongue": 380},  # kk: back of the tongue up
    6: _mouth(jaw=140, upper=-90, lower=-70, wide=-110, push=260),  # CH: rounded, protruded, a little open
    7: _mouth(jaw=70, upper=-50, lower=-40, wide=90),  # SS: teeth nearly closed, lips spread
    8: {**_mouth(jaw=200, upper=-30, lower=-30, wide=20), "raise_tongue_tip": 380},  # nn
    9: _mouth(jaw=150, upper=-50, lower=-40, wide=-80, push=160),  # RR: slightly rounded
    10: _mouth(jaw=900, upper=-90, lower=0, wide=30),  # aa: wide open
    11: _mouth(jaw=380, upper=-70, lower=-20, wide=110, corners_up=40),  # E: open, spread
    12: _mouth(jaw=220, upper=-60, lower=-30, wide=150, corners_up=50),  # ih: spread, less open
    13: _mouth(jaw=650, upper=-60, lower=-20, wide=-110, push=160),  # oh: open and rounded
    14: _mouth(jaw=230, upper=-40, lower=-20, wide=-120, push=360),  # ou: small round protruded opening
}

EXPRESSIONS: dict[int, dict[str, float]] = {
    # joy: brows relaxed, mouth open, corners pulled back towards the ears; cheeks up, lower lids up a little
    1: {
        **_mouth(jaw=180, upper=-60, lower=-40, wide=190, corners_up=260),
        **_both("lift_l_cheek", 130),
        **_both("close_b_l_eyelid", 90),
    },
    # sadness: inner brows bent upward, eyes slightly closed, mouth relaxed (corners a little down)
    2: {
        **_both("raise_l_i_eyebrow", 180),
        **_both("raise_l_m_eyebrow", 60),
        **_both("raise_l_o_eyebrow", -60),
        **_both("squeeze_l_eyebrow", 50),
        **_both("close_t_l_eyelid", 260),
        **_mouth(corners_up=-150, lower=40, wide=-20),
    },
    # anger: inner brows pulled down and together, eyes wide open, lips pressed against each other. The brows
    # come down 5.5 mm and in 3.6 mm on the default face (they came down 12 mm, below the top of the eye
    # opening, and folded the skin between the brows and the nose, which holds still: issue 13)
    3: {
        **_both("raise_l_i_eyebrow", -120),
        **_both("raise_l_m_eyebrow", -110),
        **_both("raise_l_o_eyebrow", -40),
        **_both("squeeze_l_eyebrow", 60),
        **_both("close_t_l_eyelid", -220),
        **_both("close_b_l_eyelid", 60),
        **_mouth(upper=80, lower=110, wide=-40, corners_up=-50),
        **_both("stretch_l_nose", 40),
    },
    # fear: brows raised and pulled together, inner brows bent upward, eyes tense and alert
    4: {
        **_both("raise_l_i_eyebrow", 210),
        **_both("raise_l_m_eyebrow", 140),
        **_both("raise_l_o_eyebrow", 80),
        **_both("squeeze_l_eyebrow", 90),
        **_both("close_t_l_eyelid", -260),
        **_both("close_b_l_eyelid", 80),
        **_mouth(jaw=180, upper=-40, lower=-60, wide=120, corners_up=-60),
    },
    # disgust: brows and lids relaxed, the upper lip raised and curled, asymmetrically (more on the left)
    5: {
        "lower_t_midlip": -180,
        "lower_t_midlip_o": -220,
        "lower_t_lip_lm": -210,
        "lower_t_lip_lm_o": -240,
        "lower_t_lip_rm": -120,
        "lower_t_lip_rm_o": -150,
        "push_t_lip": 120,
        "raise_l_cornerlip_o": -40,
        "raise_r_cornerlip_o": -80,
        "raise_l_cornerlip": -40,
        "raise_r_cornerlip": -80,
        "raise_nose": 160,
        "stretch_l_nose": 120,
        "stretch_r_nose": 60,
        "lift_l_cheek": 120,
        "lift_r_cheek": 60,
        "raise_b_midlip": 60,
        "push_b_lip": 80,
    },
    # surprise: brows raised, upper lids wide open, lower relaxed, jaw opened
    6: {
        **_both("raise_l_i_eyebrow", 190),
        **_both("raise_l_m_eyebrow", 200),
        **_both("raise_l_o_eyebrow", 160),
        **_both("close_t_l_eyelid", -280),
        **_mouth(jaw=620, upper=-60, lower=0, wide=-40),
    },
}


def build_library() -> Library:
    return Library({k: fap_vector(v) for k, v in VISEMES.items()}, {k: fap_vector(v) for k, v in EXPRESSIONS.items()})


def main() -> int:
    LIBRARY_DIR.mkdir(parents=True, exist_ok=True)
    build_library().save(LIBRARY_DIR / "visemes.json", LIBRARY_DIR / "expressions.json")
    print(f"wrote {LIBRARY_DIR}/visemes.json and expressions.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
