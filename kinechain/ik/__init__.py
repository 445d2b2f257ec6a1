"""kinechain.ik: inverse kinematics, kinechain's own solver on its own chains.

Modules: :mod:`~kinechain.ik.options` (``IKOptions``), :mod:`~kinechain.ik.results`
(``IKSolution``, ``IKBatch``), :mod:`~kinechain.ik.problem` (a frame's chain packed from
the batch plan, free joints, bounds, targets), :mod:`~kinechain.ik.lm` (the compiled
Levenberg-Marquardt solve), :mod:`~kinechain.ik.confirm` (the oracle's check of each
answer) and :mod:`~kinechain.ik.solver` (restarts, budgets, one target or N). A new solver
is one module beside :mod:`~kinechain.ik.lm` plus its row in
:data:`kinechain.ik.solver.SOLVERS`. ``Robot.ik`` and ``Robot.ik_batch`` call
:mod:`~kinechain.ik.solver`.
"""

from kinechain.ik.options import IKOptions
from kinechain.ik.results import IKBatch, IKSolution

__all__ = ["IKBatch", "IKOptions", "IKSolution"]
