"""kinechain.batch: forward kinematics and Jacobians for N configurations in one call.

Modules: :mod:`~kinechain.batch.plan` (what a batch evaluates, read from the robot's
layout), :mod:`~kinechain.batch.checks` (input validation), the backends
(:mod:`~kinechain.batch.numpy_backend`; numba: :mod:`~kinechain.batch.kernels`,
:mod:`~kinechain.batch.kernels_small`, :mod:`~kinechain.batch.jacobian_kernels`, with
:mod:`~kinechain.batch.kernel_math`, :mod:`~kinechain.batch.threads`,
:mod:`~kinechain.batch.notice`), :mod:`~kinechain.batch.fk` (``fk_batch``) and
:mod:`~kinechain.batch.jacobian` (``jacobian_batch``). Their timings are
:mod:`kinechain.bench`'s.
"""

from kinechain.batch.backend import BACKENDS, numba_available
from kinechain.batch.fk import fk_batch, sensor_poses_batch
from kinechain.batch.jacobian import jacobian_batch
from kinechain.batch.plan import BatchPlan, batch_plan

__all__ = [
    "BACKENDS",
    "BatchPlan",
    "batch_plan",
    "fk_batch",
    "jacobian_batch",
    "numba_available",
    "sensor_poses_batch",
]
