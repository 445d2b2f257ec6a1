"""Cost of Transform's `@` and `apply` next to bare numpy, measured in one run.

Run: python benchmarks/bench_transform.py
"""

from __future__ import annotations

import timeit

import numpy as np

from kinechain import Transform


def best(fn, number: int, repeat: int = 7) -> float:
    """Best-of-``repeat`` seconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    rng = np.random.default_rng(0)
    A = Transform.from_xyz_rpy(rng.normal(size=3), rng.normal(size=3), to_frame="a", from_frame="b")
    B = Transform.from_xyz_rpy(rng.normal(size=3), rng.normal(size=3), to_frame="b", from_frame="c")
    MA, MB = np.array(A.matrix), np.array(B.matrix)
    compose_us = best(lambda: A @ B, 20000) * 1e6
    bare_us = best(lambda: MA @ MB, 20000) * 1e6
    print(
        f"T_ab @ T_bc            : {compose_us:7.2f} us   (bare numpy 4x4 @: {bare_us:.2f} us, "
        f"x{compose_us / bare_us:.1f})"
    )
    p = rng.normal(size=(1_000_000, 3))
    R, t = np.array(A.rotation), np.array(A.translation)
    apply_ms = best(lambda: A.apply(p), 5) * 1e3
    numpy_ms = best(lambda: p @ R.T + t, 5) * 1e3
    print(
        f"apply, 1M points       : {apply_ms:7.2f} ms   (bare numpy p @ R.T + t: {numpy_ms:.2f} ms, "
        f"x{apply_ms / numpy_ms:.2f})"
    )


if __name__ == "__main__":
    main()
