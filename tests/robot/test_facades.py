"""Robot's convenience methods: full signatures that match the functions they delegate to
(issue 20: help() shows real parameters, not **kwargs), and the delegation itself."""

from __future__ import annotations

import importlib
import inspect

import numpy as np
import pytest

from kinechain.robot.model import Robot

#: method -> (module, function) it delegates to, with the robot as first argument.
DELEGATIONS = {
    "fk_batch": ("kinechain.batch.fk", "fk_batch"),
    "jacobian_batch": ("kinechain.batch.jacobian", "jacobian_batch"),
}


@pytest.mark.parametrize("method", sorted(DELEGATIONS))
def test_each_facade_has_the_full_signature_of_its_function(method):
    module, name = DELEGATIONS[method]
    target = getattr(importlib.import_module(module), name)
    mine = list(inspect.signature(getattr(Robot, method)).parameters.values())[1:]  # self
    theirs = list(inspect.signature(target).parameters.values())[1:]  # robot
    assert not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in mine), method
    as_tuples = [(p.name, p.kind, p.default) for p in mine]
    # the same names, kinds and defaults; fk_batch's Robot method makes the options
    # keyword-only (the function also takes them by position)
    if method == "fk_batch":
        assert sorted(as_tuples[:3]) == sorted((p.name, p.kind, p.default) for p in theirs[:3])
        assert {(n, d) for n, _, d in as_tuples} == {(p.name, p.default) for p in theirs}
    else:
        assert as_tuples == [(p.name, p.kind, p.default) for p in theirs], method
    doc = inspect.getdoc(getattr(Robot, method)) or ""
    assert len(doc.splitlines()) >= 3 and "See :func:" in doc, method


def test_fk_batch_returns_link_names_by_default_and_takes_frame_names(panda):
    Q = panda.random_configuration(3, seed=0)
    assert panda.fk_batch(Q).shape == (3, len(panda.link_names), 4, 4)
    every = panda.fk_batch(Q, frames=panda.frame_names)
    assert every.shape == (3, len(panda.frame_names), 4, 4)
    assert "hand_camera" in panda.frame_names and "hand_camera" not in panda.link_names
    for i in range(3):
        np.testing.assert_allclose(every[i], panda.fk(Q[i]).matrices, rtol=0, atol=1e-12)


def test_jacobian_and_at_compute_what_the_pinocchio_reference_does(panda):
    j = panda.random_configuration(seed=2)
    q = panda.q(j)
    J = panda.jacobian("panda_hand", j)
    ref = panda.layout.reference_jacobian(q, "panda_hand", panda.base_frame)
    np.testing.assert_allclose(J.matrix, ref, rtol=0, atol=1e-14)
    assert np.array_equal(panda.at(j).matrices, panda.fk(j).matrices)
    np.testing.assert_allclose(panda.at(j).matrices, panda.layout.reference_poses(q), atol=1e-14)


def test_the_sensing_operations_are_functions_of_a_state_not_robot_methods():
    for gone in ("resolve", "resolve_batch", "resolve_pixels", "project", "add_sensor"):
        assert not hasattr(Robot, gone), gone
    import kinechain

    for name in ("resolve", "project"):
        params = inspect.signature(getattr(kinechain, name)).parameters
        assert list(params)[0] == "state" and len(params) <= 8, name
