"""Value types for the command line's options, shared by every command (argparse calls
them; a bad value becomes argparse's one-line usage error and exit status 2).

May import: nothing of flowlight.
"""

from __future__ import annotations

import argparse
import math
import re


def whole_number(text: str) -> int:
    """A whole number >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative")
    return value


def positive_number(text: str) -> float:
    """A finite number > 0."""
    value = number(text)
    if not value > 0 or value == math.inf:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def number(text: str) -> float:
    """Any number float() reads (the model checks the range and says which option)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def finite_number(text: str) -> float:
    """A finite number."""
    value = number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not finite")
    return value


MAX_EXPOSURE = 200.0
"""Stops either way: float32 light spans about 2^-149 to 2^128, so past 200 stops every
preview is all black or all white (and 2^2000 overflows)."""


def exposure(text: str):
    """``auto`` or a finite number of stops within +-:data:`MAX_EXPOSURE`."""
    if text == "auto":
        return "auto"
    value = finite_number(text)
    if abs(value) > MAX_EXPOSURE:
        raise argparse.ArgumentTypeError(f"{text!r} is beyond +-{MAX_EXPOSURE:g} stops")
    return value


def window_size(text: str, smallest: int = 1) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` in pixels, each at least ``smallest``."""
    match = re.fullmatch(r"(\d+)x(\d+)", text.strip().lower())
    if not match:
        raise argparse.ArgumentTypeError(f"{text!r} is not WIDTHxHEIGHT")
    w, h = int(match.group(1)), int(match.group(2))
    if w < smallest or h < smallest:
        raise argparse.ArgumentTypeError(f"{text!r} is below {smallest}x{smallest}")
    return w, h
