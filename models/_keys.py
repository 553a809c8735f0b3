"""Response keys: how datasets and fits name a model's curves.

``stht`` (seat-to-head transmissibility, the ``head`` segment), ``tr_<part>`` (the
transmissibility of any other segment or body part), ``apparent_mass`` (kg) or
``impedance`` (N s/m). The dataset columns (``datasets/_columns.py``) and the model
curves (:func:`~seatfit.models.response_curves`) both read them here.
"""

from __future__ import annotations

import re
from difflib import get_close_matches

from seatfit._errors import DatasetError

_SEGMENT = re.compile(r"[a-z][a-z0-9_]*\Z")


def response_key(kind: str, segment: str | None) -> str:
    """``stht``, ``tr_<segment>``, ``apparent_mass`` or ``impedance``."""
    if kind == "transmissibility":
        return "stht" if segment in (None, "head") else f"tr_{segment}"
    return kind


def kind_of(key: str) -> tuple[str, str | None]:
    """``(kind, segment)`` of a response key; the inverse of :func:`response_key`."""
    if key in ("stht", "tr_head"):
        return "transmissibility", "head"
    if key in ("apparent_mass", "impedance"):
        return key, None
    if key.startswith("tr_") and _SEGMENT.match(key[3:]):
        return "transmissibility", key[3:]
    close = get_close_matches(key, ("stht", "apparent_mass", "impedance", "tr_pelvis"), n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    raise DatasetError(
        f"unknown response '{key}'",
        fix=f"{hint}use stht, tr_<segment>, apparent_mass or impedance",
    )


def is_transmissibility_key(text: str) -> bool:
    """Whether ``text`` is ``stht`` or ``tr_<name>`` with a valid segment name."""
    return text == "stht" or (text.startswith("tr_") and bool(_SEGMENT.match(text[3:])))
