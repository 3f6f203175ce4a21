"""Checks of the parameters a user passes to the package's functions.

Each returns the value converted (a finite float, or an int) or raises a one-line
:class:`~shearstudy.errors.InputError` that names the parameter, the value given and the allowed range, so
that a command prints one line instead of a traceback.
"""

from __future__ import annotations

import math

import numpy as np

from shearstudy.errors import InputError


def number(value, name: str, lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False,
           hi_open: bool = False, units: str = "") -> float:
    """``value`` as a finite float in [lo, hi] (an end excluded when ``lo_open``/``hi_open``); ``units`` are
    named in the message."""
    lo_b, hi_b = ("(" if lo_open else "["), (")" if hi_open else "]")
    allowed = f"{lo_b}{lo:g}, {hi:g}{hi_b}" + (f" ({units})" if units else "")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is not a number; allowed: {allowed}") from None
    if isinstance(value, bool) or not math.isfinite(x):
        raise InputError(f"{name} = {value!r} must be a finite number in {allowed}")
    if x < lo or x > hi or (lo_open and x == lo) or (hi_open and x == hi):
        raise InputError(f"{name} = {x:g} is outside the allowed range {allowed}")
    return x


def integer(value, name: str, lo: int, hi: int | None = None) -> int:
    """``value`` as an int in [lo, hi] (no upper bound when ``hi`` is None); booleans are refused."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo or (
            hi is not None and value > hi):
        allowed = f"[{lo}, {hi}]" if hi is not None else f"≥ {lo}"
        raise InputError(f"{name} = {value!r} must be an integer {allowed}")
    return int(value)
