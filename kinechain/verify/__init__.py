"""kinechain.verify: the independent oracle, the cross-check and the drift lab.

It stands beside the layer stack and imports nothing of kinechain but the ground:

* :mod:`kinechain.verify.oracle` (with ``oracle_geometry``, ``oracle_xml``,
  ``oracle_values``, ``oracle_jacobian``): URDF read by hand, plain 4x4 products, the
  geometric Jacobian; never Pinocchio;
* :mod:`kinechain.verify.check` (with ``report`` and ``tally``): a robot against the oracle;
* :mod:`kinechain.verify.drift` (with ``drift_inputs``): the numerical-drift lab;
* :mod:`kinechain.verify.inputs`: the named bounds (those of the command line) and the
  argument checks the check and the lab share.

The names below load lazily, so ``import kinechain.verify.oracle`` loads neither SciPy nor
the check. (The function ``check`` is ``kinechain.check`` or ``kinechain.verify.check.check``:
``kinechain.verify.check`` is the module.)
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "CheckReport",
    "DriftReport",
    "DriftRun",
    "JacobianError",
    "LinkError",
    "OracleTree",
    "forward_kinematics",
    "parse",
    "run_drift",
    "run_lab",
]

_EXPORTS = {
    "CheckReport": "kinechain.verify.report",
    "JacobianError": "kinechain.verify.report",
    "LinkError": "kinechain.verify.report",
    "DriftReport": "kinechain.verify.drift",
    "DriftRun": "kinechain.verify.drift",
    "run_drift": "kinechain.verify.drift",
    "run_lab": "kinechain.verify.drift",
    "OracleTree": "kinechain.verify.oracle",
    "forward_kinematics": "kinechain.verify.oracle",
    "parse": "kinechain.verify.oracle",
}


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kinechain.verify' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
