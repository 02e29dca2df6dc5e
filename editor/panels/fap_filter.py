"""Which FAPs a filter text selects (the FAP panel's search box), kept apart from the widgets.

A text of digits selects that FAP number; a feature-point id (`2.1`, or `fp 2.1`) selects the
FAPs that move that point; anything else matches a substring of the name or of the description.
Several words separated by commas or spaces select the union.
"""

from __future__ import annotations

import re

from codec.faps import FAPS, Fap


def fap_matches(f: Fap, text: str) -> bool:
    words = [w for w in re.split(r"[,\s]+", text.strip().lower()) if w and w != "fp"]
    if not words:
        return True
    return any(_match_word(f, w) for w in words)


def _match_word(f: Fap, w: str) -> bool:
    if w.isdigit():
        return f.number == int(w)
    if re.fullmatch(r"\d+\.\d+", w):
        return f.feature_point == w
    return w in f.name or w in f.description.lower()


def filter_faps(text: str) -> list[int]:
    """FAP numbers the text selects, in table order."""
    return [f.number for f in FAPS if fap_matches(f, text)]


def faps_of_feature_point(fp_id: str) -> list[int]:
    """Numbers of the FAPs whose feature point is `fp_id` (what a click on that point shows)."""
    return [f.number for f in FAPS if f.feature_point == fp_id]
