"""The two tone curves that turn HDR light into display values, the one place both are
written in Python (their GLSL twin: ``shaders/render/tone_curve.glsl``, tested against
this module by ``tests/test_tone.py``).

Both start from the exposed light ``x = L * 2**exposure`` (per channel) and both reach
white at about ``x = WHITE`` (4), so an exposure means the same in either:

- ``linear``: ``d = sRGB(1 - exp(-x))`` per channel (never clips, keeps order; 98% at
  x = 4). What flowlight drew before the log curve, and what ``flowlight render`` draws.
- ``log`` (the default of the previews, the paint demo, the view and the lessons):
  ``d = min(1, log2(1 + m * 2**S / WHITE) / S)`` for the largest channel ``m`` of
  ``x``, the other channels scaled with it (``x * d / m``: the hue kept), over a range
  of ``S`` stops: white at x = 4, then each stop down is 1/S of the display, to black S
  stops below white. With S = 16, a room 8 stops dimmer than the lit one shows at half
  its brightness instead of black. No sRGB step (the curve is already in display space).

``exposure="auto"`` picks the exposure from the light itself (the open cells' light,
zero-light cells left out): linear, the 99th percentile to x = 2; log, the 99.5th
percentile to x = WHITE (so at most about half a percent of the open cells saturate).
``stops="auto"`` (the log curve's range) is the span from there down to the 5th
percentile, plus one stop, within [:data:`MIN_STOPS`, :data:`MAX_STOPS`]
(:func:`auto_stops`): a scene of a wide range (two rooms, one lit through a door) gets
16 stops, a box lit all over about 6, as contrasted as the linear curve.
"""

from __future__ import annotations

from dataclasses import dataclass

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
"""The log curve's range in stops (from white at x = WHITE down to black) where none is
chosen from the light; the most :func:`auto_stops` chooses."""
MAX_STOPS, MIN_STOPS = LOG_STOPS, 6.0
AUTO = {"linear": (99.0, 2.0), "log": (99.5, WHITE)}
"""``exposure="auto"``: (percentile of the nonzero light, the x it is mapped to), by curve."""
LOW_PERCENTILE = 5.0
"""``stops="auto"``: the range reaches down to this percentile of the nonzero light."""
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


def auto_stops(light: np.ndarray) -> float:
    """The log curve's range for ``light``: from its 99.5th percentile (white, at the
    auto exposure) down to its :data:`LOW_PERCENTILE`, plus one stop, within
    [:data:`MIN_STOPS`, :data:`MAX_STOPS`] (the largest channel of the nonzero light)."""
    values = np.asarray(light, np.float64).max(axis=-1)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return LOG_STOPS
    high, low = np.percentile(values, [AUTO["log"][0], LOW_PERCENTILE])
    return float(np.clip(np.log2(high / low) + 1.0, MIN_STOPS, MAX_STOPS))


def checked_stops(stops) -> float:
    """``stops`` as a number of stops of the log curve's range, within
    [1, :data:`MAX_STOPS` x 2]."""
    try:
        value = float(stops)
    except (TypeError, ValueError):
        raise FlowlightError(f"stops: {stops!r} is not a number of stops or 'auto'") from None
    if not 1.0 <= value <= 2 * MAX_STOPS:
        raise FlowlightError(f"stops: {stops!r} is not a range of 1 to {2 * MAX_STOPS:g} stops")
    return value


def checked_exposure(exposure) -> float:
    """``exposure`` as a finite number of stops within +-:data:`MAX_EXPOSURE`."""
    try:
        stops = float(exposure)
    except (TypeError, ValueError):
        raise FlowlightError(f"exposure: {exposure!r} is not a number of stops or 'auto'") from None
    if not (np.isfinite(stops) and abs(stops) <= MAX_EXPOSURE):
        raise FlowlightError(f"exposure: {exposure!r} is not a finite number of stops within +-{MAX_EXPOSURE:g}")
    return stops


def curve(x: np.ndarray, tone: str, stops: float = LOG_STOPS) -> np.ndarray:
    """The curve ``tone`` of exposed light ``x`` (..., C), display values in [0, 1]
    (``stops``: the log curve's range)."""
    x = np.asarray(x, np.float64)
    if check_tone(tone) == "linear":
        return srgb_encode(1.0 - np.exp(-x))
    stops = checked_stops(stops)
    m = x.max(axis=-1, keepdims=True)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        d = np.minimum(1.0, np.log2(1.0 + m * (2.0**stops / WHITE)) / stops)
        shown = np.where(m > 0, x * (d / m), 0.0)
    return np.clip(np.nan_to_num(shown, nan=1.0), 0.0, 1.0)


def tone_map(light: np.ndarray, exposure="auto", tone: str = "linear", stops="auto") -> np.ndarray:
    """HDR light ``(..., C)`` to display values in [0, 1], float32, by the curve
    ``tone`` (the module docstring; ``linear`` by default, as ``flowlight render``) at
    ``exposure`` and, for the log curve, over a range of ``stops``."""
    light = np.asarray(light, np.float64)
    check_tone(tone)
    if isinstance(exposure, str) and exposure == "auto":
        exposure = auto_exposure(light, tone=tone)
    if isinstance(stops, str) and stops == "auto":
        stops = auto_stops(light) if tone == "log" else LOG_STOPS
    scale = 2.0 ** checked_exposure(exposure)
    with np.errstate(over="ignore"):  # inf light of a bright cell at a high exposure maps to white
        x = light * scale
    return curve(x, tone, stops).astype(np.float32)


def log_light_at(position, exposure: float, stops: float = LOG_STOPS) -> np.ndarray:
    """The grey light L that the log curve at ``exposure`` over ``stops`` shows as
    display value ``position`` in [0, 1] (its inverse, for the colour bar)."""
    p = np.clip(np.asarray(position, np.float64), 0.0, 1.0)
    return (2.0 ** (p * stops) - 1.0) * (WHITE / 2.0**stops) / 2.0**exposure


def describe(tone: str, stops: float = LOG_STOPS) -> str:
    """One line saying how ``tone`` shows the light (the colour bar's caption)."""
    if check_tone(tone) == "linear":
        return "shown as sRGB(1 - exp(-L \u00b7 2^exposure))"
    return f"shown as log2(1 + 2^{stops - np.log2(WHITE):.3g} \u00b7 L \u00b7 2^exposure) / {stops:.3g}: each stop 1/{stops:.3g} of the bar"


@dataclass(frozen=True)
class Tone:
    """A display's tone curve and, for the log curve, its range: what the GLSL's
    ``u_tone`` and ``u_tone_stops`` (``render/tonemap.glsl``) are set from."""

    curve: str = "linear"
    stops: float = LOG_STOPS

    def __post_init__(self):
        check_tone(self.curve)
        checked_stops(self.stops)

    @property
    def code(self) -> int:
        return TONE_CODES[self.curve]
