"""The two tone curves that turn HDR light into display values, the one place both are
written in Python (their GLSL twin: ``shaders/render/tone_curve.glsl``, tested against
this module by ``tests/test_tone.py``).

Both start from the exposed light ``x = L * 2**exposure`` (per channel) and both reach
white at about ``x = WHITE`` (4), so an exposure means the same in either:

- ``linear``: ``d = sRGB(1 - exp(-x))`` per channel (never clips, keeps order; 98% at
  x = 4). What flowlight drew before the log curve, and what ``flowlight render`` draws.
- ``log`` (the default of the previews, the paint demo, the view and the lessons):
  ``d = min(1, log2(1 + m * 2**LOG_STOPS / WHITE) / LOG_STOPS)`` for the largest
  channel ``m`` of ``x``, the other channels scaled with it (``x * d / m``: the hue
  kept). White at x = 4, then each stop down is 1/16 of the display range, to black
  16 stops below white: a room 8 stops dimmer than the lit one shows at half its
  brightness instead of black. No sRGB step (the curve is already in display space).

``exposure="auto"`` picks the exposure from the light itself (the open cells' light,
zero-light cells left out): linear, the 99th percentile to x = 2; log, the 99.5th
percentile to x = WHITE (so at most about half a percent of the open cells saturate).
"""

from __future__ import annotations

import numpy as np

from flowlight.model.errors import FlowlightError

TONES = ("log", "linear")
"""The tone curves by name; the first is the default of every display."""
DEFAULT_TONE = TONES[0]
TONE_CODES = {"linear": 0, "log": 1}
"""The ``u_tone`` value of each curve in the GLSL (``shaders/render/tone_curve.glsl``);
an unset uniform is 0, the linear curve (``flowlight render``)."""
WHITE = 4.0
"""The exposed light ``x`` that both curves show as (about) white."""
LOG_STOPS = 16.0
"""The log curve's range in stops: from white at x = WHITE down to black."""
AUTO = {"linear": (99.0, 2.0), "log": (99.5, WHITE)}
"""``exposure="auto"``: (percentile of the nonzero light, the x it is mapped to), by curve."""
MAX_EXPOSURE = 200.0  # stops either way (flowlight.arguments.MAX_EXPOSURE, the same reason)


def check_tone(tone) -> str:
    """``tone`` if it names a curve of :data:`TONES`; else one :class:`FlowlightError`."""
    if tone not in TONES:
        raise FlowlightError(f"tone: {tone!r} is not one of {', '.join(TONES)}")
    return tone


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function, linear [0, 1] to encoded [0, 1]."""
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """The inverse of :func:`srgb_encode`."""
    x = np.clip(encoded, 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def auto_exposure(light: np.ndarray, percentile: float | None = None, level: float | None = None, *, tone: str = "linear") -> float:
    """The exposure that maps the ``percentile`` of the nonzero light (the largest
    channel of each value) to x = ``level``; by default the curve's :data:`AUTO` pair
    (linear: the 99th percentile to x = 2)."""
    default_percentile, default_level = AUTO[check_tone(tone)]
    percentile = default_percentile if percentile is None else percentile
    level = default_level if level is None else level
    values = np.asarray(light, np.float64).max(axis=-1)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return 0.0
    return float(np.log2(level / np.percentile(values, percentile)))


def checked_exposure(exposure) -> float:
    """``exposure`` as a finite number of stops within +-:data:`MAX_EXPOSURE`."""
    try:
        stops = float(exposure)
    except (TypeError, ValueError):
        raise FlowlightError(f"exposure: {exposure!r} is not a number of stops or 'auto'") from None
    if not (np.isfinite(stops) and abs(stops) <= MAX_EXPOSURE):
        raise FlowlightError(f"exposure: {exposure!r} is not a finite number of stops within +-{MAX_EXPOSURE:g}")
    return stops


def curve(x: np.ndarray, tone: str) -> np.ndarray:
    """The curve ``tone`` of exposed light ``x`` (..., C), display values in [0, 1]."""
    x = np.asarray(x, np.float64)
    if check_tone(tone) == "linear":
        return srgb_encode(1.0 - np.exp(-x))
    m = x.max(axis=-1, keepdims=True)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        d = np.minimum(1.0, np.log2(1.0 + m * (2.0**LOG_STOPS / WHITE)) / LOG_STOPS)
        shown = np.where(m > 0, x * (d / m), 0.0)
    return np.clip(np.nan_to_num(shown, nan=1.0), 0.0, 1.0)


def tone_map(light: np.ndarray, exposure="auto", tone: str = "linear") -> np.ndarray:
    """HDR light ``(..., C)`` to display values in [0, 1], float32, by the curve
    ``tone`` (the module docstring; ``linear`` by default, as ``flowlight render``)."""
    light = np.asarray(light, np.float64)
    check_tone(tone)
    if isinstance(exposure, str) and exposure == "auto":
        exposure = auto_exposure(light, tone=tone)
    stops = checked_exposure(exposure)
    with np.errstate(over="ignore"):  # inf light of a bright cell at a high exposure maps to white
        x = light * 2.0**stops
    return curve(x, tone).astype(np.float32)


def log_light_at(position, exposure: float) -> np.ndarray:
    """The grey light L that the log curve at ``exposure`` shows as display value
    ``position`` in [0, 1] (its inverse, for the colour bar)."""
    p = np.clip(np.asarray(position, np.float64), 0.0, 1.0)
    return (2.0 ** (p * LOG_STOPS) - 1.0) * (WHITE / 2.0**LOG_STOPS) / 2.0**exposure


def describe(tone: str) -> str:
    """One line saying how ``tone`` shows the light (the colour bar's caption)."""
    if check_tone(tone) == "linear":
        return "shown as sRGB(1 - exp(-L \u00b7 2^exposure))"
    return f"shown as log2(1 + 2^{LOG_STOPS - np.log2(WHITE):g} \u00b7 L \u00b7 2^exposure) / {LOG_STOPS:g}: each stop 1/{LOG_STOPS:g} of the bar"
