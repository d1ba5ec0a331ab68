"""Numbers as text in tables and reports: round-off of a quantity that symmetry makes zero shown as 0.

At sweep 90 deg the side force, the point of action's a_x and the friction angle delta_x are zero by
symmetry; the trigonometry leaves round-off (1e-14 N, 1e-19 m, 1e-15 deg), which shown raw reads
"-1.808e-14" or "-0". Here a value under its unit's round-off bound, far below anything a tillage tool
meets, is shown as 0, and no text says "-0". The numbers themselves (JSON, CSV) stay as computed.
"""

from __future__ import annotations

import math

ROUND_OFF = {"N": 1e-9, "m": 1e-12, "deg": 1e-9, "N m": 1e-9}  # forces of 1-10,000 N, lengths of mm to m,
# angles of deg, torques of forces at arms of 0.1 m


def number_text(value: float, spec: str = ".4g", unit: str | None = None) -> str:
    """``format(value, spec)``, with |value| under ``ROUND_OFF[unit]`` shown as 0 and no sign on a zero."""
    x = float(value)
    if unit in ROUND_OFF and math.isfinite(x) and abs(x) < ROUND_OFF[unit]:
        x = 0.0
    text = format(x, spec)
    mantissa = text.lower().split("e")[0]
    if text.startswith("-") and math.isfinite(x) and not any(ch in "123456789" for ch in mantissa):
        text = text[1:]  # "-0", "-0.00", "-0e+00": a zero after rounding
    return text


def force_text(value: float, spec: str = ".0f") -> str:
    """A force in N as text (:func:`number_text`)."""
    return number_text(value, spec, "N")
