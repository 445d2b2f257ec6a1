"""The solver's self-check (``kinechain check --ik``): random reachable targets of a robot's
deepest frame, each solved and confirmed by the oracle.

The robot is taken duck-typed (this layer never imports the robot layer): it needs
``name``, ``dof``, ``joint_names``, ``link_names``, ``layout``, ``random_configuration``,
``at`` and ``ik``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from kinechain.checks import whole_number
from kinechain.errors import NoSolutionError
from kinechain.ik.options import IKOptions
from kinechain.ik.problem import chain_of

__all__ = ["CHECK_BUDGET_S", "IKCheck", "MAX_IK_SAMPLES", "check_ik", "deepest_frame"]

#: Time budget of each target of the self-check [s].
CHECK_BUDGET_S = 0.05
#: Most targets per robot.
MAX_IK_SAMPLES = 1000


@dataclass(frozen=True)
class IKCheck:
    """One robot's self-check.

    Attributes:
        robot: the robot's name; frame: the frame solved (``None``: nothing moves).
        targets: targets tried; solved: answers converged and confirmed by the oracle.
        oracle_position_error, oracle_rotation_error: the oracle's worst error over the
            answers [m] and [rad].
        passed: every target solved (vacuously true without a movable chain).
    """

    robot: str
    frame: str | None
    targets: int
    solved: int
    oracle_position_error: float
    oracle_rotation_error: float

    @property
    def passed(self) -> bool:
        """Every target solved and confirmed."""
        return self.solved == self.targets

    def to_dict(self) -> dict[str, Any]:
        """The report as plain data (``--json``)."""
        return {**asdict(self), "passed": self.passed}


def deepest_frame(robot: Any) -> str | None:
    """The link moved by the most joints (the first of equals), or None when none moves."""
    best, count = None, 0
    for link in robot.link_names:
        n = len(chain_of(robot.layout, link).columns)
        if n > count:
            best, count = link, n
    return best


def check_ik(robot: Any, samples: Any = 5, seed: Any = 0) -> IKCheck:
    """Solve ``samples`` targets of :func:`deepest_frame`, each the FK of a random in-limit
    configuration, from another random configuration, within :data:`CHECK_BUDGET_S` each."""
    samples = whole_number(samples, "samples", 0, MAX_IK_SAMPLES, "MAX_IK_SAMPLES")
    frame = deepest_frame(robot)
    if frame is None:
        return IKCheck(robot.name, None, 0, 0, 0.0, 0.0)
    rng = np.random.default_rng(seed)
    options = IKOptions(time_budget=CHECK_BUDGET_S, seed=int(rng.integers(2**31 - 1)))
    solved, worst = 0, [0.0, 0.0]
    for _ in range(samples):
        target = robot.at(robot.random_configuration(seed=rng))[frame]
        try:
            sol = robot.ik(target, frame, robot.random_configuration(seed=rng), options=options)
        except NoSolutionError:
            continue
        solved += bool(sol.converged and sol.confirmed)
        worst = [max(worst[0], sol.oracle_error[0]), max(worst[1], sol.oracle_error[1])]
    return IKCheck(robot.name, frame, samples, solved, worst[0], worst[1])
