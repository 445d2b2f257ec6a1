"""What an inverse-kinematics call may spend and what counts as solved: :class:`IKOptions`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kinechain.checks import bounded_float, whole_number
from kinechain.errors import ConfigurationError

__all__ = [
    "DEFAULT_OPTIONS",
    "DEFAULT_TOLERANCE_M",
    "DEFAULT_TOLERANCE_RAD",
    "IKOptions",
    "MAX_BUDGET_S",
    "MAX_ITERATIONS",
    "MAX_RESTARTS",
    "MODES",
    "options_value",
]

#: Default position tolerance [m] and rotation tolerance [rad] of a solution.
DEFAULT_TOLERANCE_M = 1e-6
DEFAULT_TOLERANCE_RAD = 1e-6
#: Largest time budget accepted [s] (an hour).
MAX_BUDGET_S = 3600.0
#: Largest iteration budget and restart count accepted.
MAX_ITERATIONS = 10**9
MAX_RESTARTS = 10**7
#: Largest orientation weight accepted [m/rad].
MAX_WEIGHT = 1e6
#: What a solution must reach: the whole pose; the frame's origin only; the origin, with the
#: orientation pursued as far as it goes with weight ``orientation_weight``.
MODES = ("pose", "position", "weighted")


@dataclass(frozen=True)
class IKOptions:
    """The settings of :meth:`Robot.ik` and :meth:`Robot.ik_batch` (frozen; pickles small).

    Attributes:
        position_tolerance: largest distance of the frame's origin from the target's [m].
        rotation_tolerance: largest angle of ``R_target^T R_frame`` [rad] (``"pose"`` mode;
            ``"weighted"`` mode reports it as reached when within it).
        time_budget: wall time one target may take [s] (``Robot.ik``; ``None``: no bound
            but the iterations). ``Robot.ik_batch`` bounds each target by its iterations
            and restarts only.
        max_iterations: Levenberg-Marquardt iterations one target may take over all its
            restarts (``None``: bounded by time, or by the restarts).
        restarts: random restarts one target may take after the start (``None``: 1000
            for ``ik`` within its time budget, 200 per target for ``ik_batch``).
        mode: ``"pose"`` (position and orientation), ``"position"`` (the origin only) or
            ``"weighted"`` (the origin; the orientation as near as it goes, weighted by
            ``orientation_weight``; converged with the position alone).
        orientation_weight: metres one radian of orientation error counts as [m/rad]
            (``"pose"`` and ``"weighted"`` modes; 1.0 weighs 1 mrad as 1 mm).
        seed: seed of the random restarts (a whole number: the same answer every run).
    """

    position_tolerance: float = DEFAULT_TOLERANCE_M
    rotation_tolerance: float = DEFAULT_TOLERANCE_RAD
    time_budget: float | None = 0.05
    max_iterations: int | None = None
    restarts: int | None = None
    mode: str = "pose"
    orientation_weight: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_tolerance", "rotation_tolerance"):
            unit = " m" if name == "position_tolerance" else " rad"
            value = bounded_float(getattr(self, name), f"IKOptions({name}=...)", 1.0, unit)
            if not value > 0.0:
                raise ConfigurationError(f"IKOptions({name}=...) must be > 0, got {value:g}")
            object.__setattr__(self, name, value)
        if self.time_budget is not None:
            what = "IKOptions(time_budget=...)"
            budget = bounded_float(self.time_budget, what, MAX_BUDGET_S, " s")
            if not budget > 0.0:
                raise ConfigurationError(f"{what} must be > 0 s (or None), got {budget:g}")
            object.__setattr__(self, "time_budget", budget)
        if self.max_iterations is not None:
            n = whole_number(self.max_iterations, "IKOptions(max_iterations=...)", 1,
                             MAX_ITERATIONS, "MAX_ITERATIONS")  # fmt: skip
            object.__setattr__(self, "max_iterations", n)
        if self.restarts is not None:
            n = whole_number(self.restarts, "IKOptions(restarts=...)", 0, MAX_RESTARTS,
                             "MAX_RESTARTS")  # fmt: skip
            object.__setattr__(self, "restarts", n)
        if self.mode not in MODES:
            raise ConfigurationError(
                f"IKOptions(mode=...) must be one of {list(MODES)}, got {self.mode!r}"
            )
        weight = bounded_float(self.orientation_weight, "IKOptions(orientation_weight=...)",
                               MAX_WEIGHT, " m/rad")  # fmt: skip
        if not weight > 0.0:
            raise ConfigurationError(
                f"IKOptions(orientation_weight=...) must be > 0 m/rad, got {weight:g}; "
                'mode="position" leaves the orientation out'
            )
        object.__setattr__(self, "orientation_weight", weight)
        seed = whole_number(self.seed, "IKOptions(seed=...)", 0, 2**31 - 1)
        object.__setattr__(self, "seed", seed)
        if self.time_budget is None and self.max_iterations is None and self.restarts is None:
            raise ConfigurationError(
                "IKOptions: time_budget=None needs a bound: pass max_iterations=... or restarts=..."
            )


#: The options of a call given none.
DEFAULT_OPTIONS = IKOptions()


def options_value(options: Any) -> IKOptions:
    """``options`` as IKOptions (``None``: the defaults), else a ConfigurationError."""
    if options is None:
        return DEFAULT_OPTIONS
    if not isinstance(options, IKOptions):
        raise ConfigurationError(
            f"options must be a kinechain.IKOptions, got {type(options).__name__}; "
            "pass options=kc.IKOptions(...)"
        )
    return options
