"""The bounds joint values are sampled from: the limits, or one turn or 2 m inside them
where a joint is unlimited or absurdly wide (``Robot.random_configuration``, ``check``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinechain.errors import ConfigurationError

__all__ = [
    "MAX_RANDOM_ROWS",
    "draw",
    "UNBOUNDED_ANGLE",
    "UNBOUNDED_LENGTH_M",
    "WIDE_ANGLE_SPAN",
    "WIDE_LENGTH_SPAN_M",
    "sampling_bounds",
]

#: Sampling half-range for joints without finite limits, or with absurdly wide ones
#: (:data:`WIDE_ANGLE_SPAN`, :data:`WIDE_LENGTH_SPAN_M`): one turn for angles [rad], a
#: metre either way for lengths [m].
UNBOUNDED_ANGLE = math.pi
UNBOUNDED_LENGTH_M = 1.0

#: An angle joint whose limits span more than this is sampled over one turn
#: (``2 UNBOUNDED_ANGLE``) inside its limits [rad]: four turns, wider than any registry
#: robot's real limits (anymal's +-9.42, solo's +-10 rad), far narrower than the +-1e16 rad
#: that iris's rotors write for "unlimited".
WIDE_ANGLE_SPAN = 8 * math.pi

#: A length joint whose limits span more than this is sampled over ``2 UNBOUNDED_LENGTH_M``
#: inside its limits [m].
WIDE_LENGTH_SPAN_M = 100.0


def sampling_bounds(
    lower: np.ndarray, upper: np.ndarray, units: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` to sample uniformly from, read-only, (dof,) [rad or m]: the limits,
    except for a joint without finite limits or with limits wider than
    :data:`WIDE_ANGLE_SPAN` / :data:`WIDE_LENGTH_SPAN_M`, sampled over a window of
    ``2 UNBOUNDED_ANGLE`` (one turn) or ``2 UNBOUNDED_LENGTH_M`` inside its limits, as
    nearly centred on 0 as they allow (``[-pi, pi]`` for an unlimited joint)."""
    metres = np.array([u == "m" for u in units], bool).reshape(-1)
    half = np.where(metres, UNBOUNDED_LENGTH_M, UNBOUNDED_ANGLE)
    with np.errstate(invalid="ignore"):  # inf - inf for an unlimited joint: NaN, not wide
        span = upper - lower
    wide = ~(span <= np.where(metres, WIDE_LENGTH_SPAN_M, WIDE_ANGLE_SPAN))  # NaN too
    start = np.clip(-half, np.where(np.isfinite(lower), lower, -np.inf), upper - 2 * half)
    start = np.where(np.isfinite(start), start, -half)
    lo = np.where(wide, start, lower).astype(float)
    hi = np.where(wide, start + 2 * half, upper).astype(float)
    lo.flags.writeable = hi.flags.writeable = False
    return lo, hi


#: The most configurations :func:`draw` gives in one call (a 7-dof robot: 560 MB).
MAX_RANDOM_ROWS = 10_000_000


def draw(bounds: tuple[np.ndarray, np.ndarray], n: Any, seed: Any) -> np.ndarray:
    """Uniform joint values within ``bounds`` (:func:`sampling_bounds`), shape (dof,) for
    ``n=None`` or (n, dof) [rad or m]. ``seed``: an int seed, a ``numpy.random.Generator``
    or ``None`` (fresh entropy). Raises ConfigurationError for a count that is not a whole
    number in ``[0, MAX_RANDOM_ROWS]`` or a seed that is none of those."""
    if isinstance(n, np.random.Generator):  # random_configuration(rng): the rng is the seed
        n, seed = None, n
    if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0):
        raise ConfigurationError(
            f"random_configuration(n=...) takes a count >= 0 or None, got {n!r}; "
            "pass a seed as seed=..."
        )
    if n is not None and n > MAX_RANDOM_ROWS:
        raise ConfigurationError(
            f"random_configuration: n must be a whole number of configurations in "
            f"[0, MAX_RANDOM_ROWS = {MAX_RANDOM_ROWS:,}], got {n!r}"
        )
    if not (seed is None or isinstance(seed, np.random.Generator)) and (
        isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
    ):
        raise ConfigurationError(
            f"random_configuration: seed must be a whole number >= 0, a "
            f"numpy.random.Generator or None, got {seed!r:.40}"
        )
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    lo, hi = bounds
    return rng.uniform(lo, hi, size=(len(lo),) if n is None else (int(n), len(lo)))
