"""kinechain.bench: timings of kinechain's queries next to their Pinocchio baselines.

It sits at the faces level, above every layer it measures: only ``kinechain bench``
(:mod:`kinechain.cli.commands_verify`) and the scripts in ``benchmarks/`` import it, and no
layer of the library does. :mod:`~kinechain.bench.batch` times batched forward kinematics
(:func:`~kinechain.bench.batch.bench`), :mod:`~kinechain.bench.single` the
single-configuration calls (:func:`~kinechain.bench.single.run`). Nothing is re-exported
here: each name is its module's.
"""
