"""The high-level FAPs' vocabularies: 14 visemes (FAP 1) and 6 expressions (FAP 2).

Source: ../shared/spec/mpeg4-fba.md section 7 (visage FAP1.h/FAP2.h, the standard's wording
as reproduced by visage). The standard defines them only in words; the FAP vectors that
realise them are the renderer's own (muscles/ and assets/library/).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Viseme:
    number: int
    name: str
    phonemes: str
    examples: str


@dataclass(frozen=True)
class Expression:
    number: int
    name: str
    definition: str


VISEMES: tuple[Viseme, ...] = (
    Viseme(0, "none", "", "(neutral)"),
    Viseme(1, "PP", "p, b, m", "put, bed, mill"),
    Viseme(2, "FF", "f, v", "far, voice"),
    Viseme(3, "TH", "T, D", "think, that"),
    Viseme(4, "DD", "t, d", "tip, doll"),
    Viseme(5, "kk", "k, g", "call, gas"),
    Viseme(6, "CH", "tS, dZ, S", "chair, join, she"),
    Viseme(7, "SS", "s, z", "sir, zeal"),
    Viseme(8, "nn", "n, l", "lot, not"),
    Viseme(9, "RR", "r", "red"),
    Viseme(10, "aa", "A:", "car"),
    Viseme(11, "E", "e", "bed"),
    Viseme(12, "ih", "I", "tip"),
    Viseme(13, "oh", "Q", "top"),
    Viseme(14, "ou", "U", "book"),
)

EXPRESSIONS: tuple[Expression, ...] = (
    Expression(0, "neutral", "All face muscles are relaxed."),
    Expression(
        1, "joy", "The eyebrows are relaxed. The mouth is open and the mouth corners pulled back toward the ears."
    ),
    Expression(2, "sadness", "The inner eyebrows are bent upward. The eyes are slightly closed. The mouth is relaxed."),
    Expression(
        3,
        "anger",
        "The inner eyebrows are pulled downward and together. The eyes are wide open. "
        "The lips are pressed against each other or opened to expose the teeth.",
    ),
    Expression(
        4,
        "fear",
        "The eyebrows are raised and pulled together. The inner eyebrows are bent upward. "
        "The eyes are tense and alert.",
    ),
    Expression(
        5,
        "disgust",
        "The eyebrows and eyelids are relaxed. The upper lip is raised and curled, often asymmetrically.",
    ),
    Expression(
        6,
        "surprise",
        "The eyebrows are raised. The upper eyelids are wide open, the lower relaxed. The jaw is opened.",
    ),
)

N_VISEMES = 14  # selects 1..14; 0 = none
N_EXPRESSIONS = 6  # selects 1..6; 0 = neutral
MAX_BLEND = 63  # viseme_blend and expression intensities are 0..63


def viseme(key: int | str) -> Viseme:
    for v in VISEMES:
        if v.number == key or v.name == key or (isinstance(key, str) and v.name.lower() == key.lower()):
            return v
    raise KeyError(f"no viseme {key!r} (0..14 or a name such as 'aa')")


def expression(key: int | str) -> Expression:
    for e in EXPRESSIONS:
        if e.number == key or (isinstance(key, str) and e.name == key.lower()):
            return e
    raise KeyError(f"no expression {key!r} (0..6 or joy, sadness, anger, fear, disgust, surprise)")
