"""The kernels of single queries (a configuration as a batch of one, chosen once per robot):
the same poses as the Pinocchio reference path (to float64 rounding) and as ``fk_batch``
(bit for bit), the same errors as the numpy kernels, the caller's arrays untouched, safe
from many threads and across fork."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import kinechain as kc
from kinechain.batch import backend
from kinechain.batch import compiled_single as single
from kinechain.batch.backend import numba_available
from kinechain.batch.fk import fk_batch
from kinechain.errors import KinechainError

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba is not installed")

#: Robots with each kind of joint value: mimic fingers (panda), continuous wheels
#: (tiago_dual), a floating base (solo12), a prismatic torso (pr2), a sensor frame
#: (ur5_camera), the source document's arm (worked_example_arm).
ROBOTS = ("panda", "ur5_camera", "solo12", "tiago_dual", "pr2", "worked_example_arm")

#: Agreement of the compiled and Pinocchio poses [m, or dimensionless for rotations].
AGREEMENT = 4e-15


def _reference(robot, v, base_pose=None):
    """Every frame's pose by the Pinocchio reference path, (F, 4, 4) [m]."""
    return robot.layout.reference_poses(robot.q(v, base_pose=base_pose, check_limits=False))


def _reference_transform(robot, a, b, v):
    P = _reference(robot, v)
    return np.linalg.inv(P[robot.layout.index(a)]) @ P[robot.layout.index(b)]


def _numpy_robot(monkeypatch, name):
    """``name`` built where numba is not installed: its kernels are numpy's."""
    with monkeypatch.context() as m:
        m.setattr(backend, "numba_available", lambda: False)
        return kc.load(name)


@pytest.mark.parametrize("name", ROBOTS)
def test_fk_transform_and_at_agree_with_pinocchio_and_equal_fk_batch(name):
    robot = kc.load(name)
    assert single.compile_kernels(robot.layout) > 0
    rng = np.random.default_rng(7)
    frames = robot.frame_names
    worst = 0.0
    for v in robot.random_configuration(20, seed=rng):
        poses = robot.fk(v)
        ref = _reference(robot, v)
        scale = max(1.0, float(np.abs(ref[:, :3, 3]).max()))
        worst = max(worst, float(np.abs(poses.matrices - ref).max()) / scale)
        assert np.array_equal(poses.matrices, robot.fk_batch(v[None], frames=frames)[0])
        a, b = frames[-1], frames[len(frames) // 2]
        T = robot.transform(a, b, v)
        T_ref = _reference_transform(robot, a, b, v)
        assert (T.to_frame, T.from_frame, T.unit) == (a, b, "m")
        np.testing.assert_allclose(T.matrix, T_ref, rtol=0, atol=AGREEMENT * scale)
        # T_ab = T_base_a^-1 T_base_b from the compiled poses themselves
        M = np.linalg.inv(poses[a].matrix) @ poses[b].matrix
        np.testing.assert_allclose(T.matrix, M, rtol=0, atol=AGREEMENT * scale)
        d = dict(zip(robot.joint_names, v.tolist()))
        assert np.array_equal(robot.transform(a, b, d).matrix, T.matrix)
        state = robot.at(v)
        assert np.array_equal(state.matrices, poses.matrices)
        np.testing.assert_array_equal(state.values, v)
    assert worst < AGREEMENT


def test_the_kernels_really_serve_the_calls(panda):
    """Bits differ from Pinocchio's for some configuration: the kernels' path is taken."""
    V = panda.random_configuration(50, seed=3)
    differ = sum(not np.array_equal(panda.fk(v).matrices, _reference(panda, v)) for v in V)
    assert differ > 0


def _bad_inputs(robot):
    n = robot.joint_names
    v = robot.values()
    out_of_limits = v.copy()
    out_of_limits[0] = robot.joints[n[0]].upper + 1.0
    nan = v.copy()
    nan[2] = np.nan
    huge = v.copy()
    huge[1] = 1e300
    full = dict(zip(n, v.tolist()))
    return [
        ("limits", out_of_limits, {}),
        ("nan", nan, {}),
        ("nan, no limits", nan, {"check_limits": False}),
        ("huge, no limits", huge, {"check_limits": False}),
        ("short", v[:-1].copy(), {}),
        ("bool dict value", {**full, n[0]: True}, {}),
        ("string dict value", {**full, n[0]: "0.1"}, {}),
        (
            "unknown joint",
            {**{k: x for k, x in full.items() if k != n[0]}, "panda_joint9": 0.0},
            {},
        ),
        ("extra joint", {**full, "nope": 0.0}, {}),
        ("strict, partial", {n[0]: 0.1}, {"strict": True}),
        ("dict out of limits", {**full, n[0]: 99.0}, {}),
        ("complex", v.astype(complex), {}),
        ("int beyond float64", {**full, n[0]: 10**400}, {}),
        (
            "numpy scalars",
            {k: np.float32(x) if i % 2 else np.int64(0) for i, (k, x) in enumerate(full.items())},
            {},
        ),
        ("ints and floats", {**full, n[1]: 0}, {}),
    ]


def _outcome(fn):
    try:
        return "ok", fn()
    except KinechainError as exc:
        return type(exc).__name__, str(exc)


@pytest.mark.parametrize("call", ["fk", "transform", "at"])
def test_every_bad_input_raises_the_same_error_with_either_kernels(monkeypatch, panda, call):
    plain = _numpy_robot(monkeypatch, "panda")

    def run(joints, kw, panda=panda):
        if call == "fk":
            return panda.fk(joints, **kw).matrices.tolist()
        if call == "transform":
            return panda.transform("panda_hand", "panda_link3", joints, **kw).matrix.tolist()
        kw.pop("strict", None)
        return panda.at(joints, **kw).matrices.tolist()

    cases = _bad_inputs(panda)
    before = [_outcome(lambda j=j, kw=kw: run(j, dict(kw), plain)) for _, j, kw in cases]
    after = [_outcome(lambda j=j, kw=kw: run(j, dict(kw))) for _, j, kw in cases]
    for (label, _, _), b, a in zip(cases, before, after):
        if b[0] == "ok":
            np.testing.assert_allclose(a[1], b[1], rtol=0, atol=AGREEMENT, err_msg=label)
        else:
            assert a == b, label
    raised = [label for (label, _, _), b in zip(cases, before) if b[0] != "ok"]
    assert len(raised) >= 10, raised  # the cases are errors, not accidents


def test_unknown_frames_and_base_poses_take_the_batch_path_of_one():
    robot = kc.load("panda")
    with pytest.raises(kc.FrameNotFoundError, match='did you mean "panda_hand"'):
        robot.transform("panda_hnd", "panda_link0", robot.values())
    solo = kc.load("solo12", floating_base=True)
    v = solo.values()
    B = kc.Transform(np.eye(3), [0.1, -0.2, 0.3], to_frame=solo.base_frame, from_frame="x")
    got = solo.fk(v, base_pose=B.matrix)
    bases = np.array([[0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 1.0]])
    one = solo.fk_batch(v[None], frames=solo.frame_names, base_poses=bases)[0]
    assert np.array_equal(got.matrices, one)  # the batch path of one served it
    ref = _reference(solo, v, B.matrix)
    np.testing.assert_allclose(got.matrices, ref, rtol=0, atol=AGREEMENT)


def test_caller_arrays_are_untouched_and_results_read_only(panda):
    v = panda.random_configuration(1, seed=1)[0]
    keep = v.copy()
    ro = v.copy()
    ro.setflags(write=False)
    strided = np.repeat(v, 3)[::3]
    T = panda.transform("panda_hand", "panda_link0", v)
    assert np.array_equal(v, keep)
    for w in (ro, strided):
        assert np.array_equal(panda.transform("panda_hand", "panda_link0", w).matrix, T.matrix)
        assert np.array_equal(panda.fk(w).matrices, panda.fk(v).matrices)
    assert not T.matrix.flags.writeable and not panda.fk(v).matrices.flags.writeable
    with pytest.raises(ValueError):
        T.matrix[0, 0] = 2.0


def test_many_threads_get_the_serial_answers(ur5):
    rng = np.random.default_rng(11)
    V = ur5.random_configuration(64, seed=rng)
    frames = ur5.frame_names
    expected = [ur5.fk_batch(v[None], frames=frames)[0] for v in V]
    wrong = []
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:

        def worker(seed: int) -> None:
            order = np.random.default_rng(seed).permutation(len(V))
            for _ in range(20):
                for k in order:
                    if not np.array_equal(ur5.fk(V[k]).matrices, expected[k]):
                        wrong.append(k)
                    T = ur5.transform(frames[-1], frames[1], V[k])
                    M = np.linalg.inv(expected[k][-1]) @ expected[k][1]
                    if np.abs(T.matrix - M).max() > 1e-14:
                        wrong.append(-k)

        threads = [threading.Thread(target=worker, args=(s,)) for s in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert wrong == []


def test_a_child_forked_after_a_query_computes_the_same():
    script = textwrap.dedent(
        """
        import os, sys
        import numpy as np
        import kinechain as kc
        r = kc.load("panda")
        v = r.random_configuration(1, seed=2)[0]
        M = r.fk(v).matrices
        pid = os.fork()
        if pid == 0:
            ok = np.array_equal(r.fk(v).matrices, M)
            T = r.transform("panda_link0", "panda_hand", v)  # T_base_hand
            ok &= np.array_equal(T.matrix, M[r.layout.index("panda_hand")])
            os._exit(0 if ok else 3)
        _, status = os.waitpid(pid, 0)
        sys.exit(os.waitstatus_to_exitcode(status))
        """
    )
    res = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=180,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]


def test_a_robot_the_one_call_kernels_do_not_take_runs_the_batch_path(monkeypatch, panda):
    """A plan with drift checks (a chain DRIFT_CHECK_DEPTH deep) runs the batch path of one."""
    from kinechain.batch import plan as plan_module

    monkeypatch.setattr(plan_module, "DRIFT_CHECK_DEPTH", 2)
    fresh = kc.load("panda")
    assert single.program_for(fresh.layout) is None
    v = fresh.values()
    M = fresh.fk(v).matrices
    assert np.array_equal(M, fresh.fk_batch(v[None], frames=fresh.frame_names)[0])
    np.testing.assert_allclose(M, _reference(fresh, v), rtol=0, atol=AGREEMENT)


def test_small_fk_batches_equal_the_full_path_and_raise_its_errors(panda):
    rng = np.random.default_rng(5)
    Q = panda.random_configuration(6, seed=rng)
    bad = Q.copy()
    bad[2, 3] = np.nan
    wide = panda.random_configuration(3, seed=rng)[:, :-1].copy()
    cases = [
        (Q, {}), (Q[:1], {}), (Q[:0], {}), (Q[::2], {}), (np.asfortranarray(Q), {}),
        (Q, {"frames": ["panda_hand", "panda_link3"]}), (Q, {"frames": ("panda_hand",)}),
        (Q, {"frames": panda.frame_names}), (np.repeat(Q, 2, axis=0), {}),
        (bad, {}), (bad, {"check_limits": False}), (Q * 10, {}), (wide, {}),
        (Q, {"frames": ["panda_hnd"]}), (Q, {"frames": "panda_hand"}), (Q, {"frames": [3]}),
        (Q.astype(np.float32), {}), (Q.tolist(), {}),
    ]  # fmt: skip
    before = [_outcome(lambda a=a, kw=kw: fk_batch(panda, a, **kw)) for a, kw in cases]
    ro = Q.copy()
    ro.setflags(write=False)
    cases.append((ro, {}))
    before.append(before[0])
    after = [_outcome(lambda a=a, kw=kw: panda.fk_batch(a, **kw)) for a, kw in cases]
    for k, (b, a) in enumerate(zip(before, after)):
        assert a[0] == b[0], k
        if a[0] == "ok":
            assert a[1].shape == b[1].shape and np.array_equal(a[1], b[1]), k
        else:
            assert a[1] == b[1], k
    assert sum(b[0] != "ok" for b in before) == 7
    assert np.array_equal(Q, ro)  # the caller's rows are untouched


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobians_agree_with_pinocchio_in_every_expression_frame(name):
    robot = kc.load(name)
    rng = np.random.default_rng(13)
    links, frames = robot.link_names, robot.frame_names
    cases = [(links[-1], None), (links[-1], links[-1]), (frames[len(frames) // 2], links[1])]
    for v in robot.random_configuration(8, seed=rng):
        for frame, expressed_in in cases:
            J = robot.jacobian(frame, v, expressed_in=expressed_in)
            out = expressed_in or robot.base_frame
            q = robot.q(v)
            ref = robot.layout.reference_jacobian(q, frame, out)
            assert (J.frame, J.expressed_in, J.joint_names) == (frame, out, robot.joint_names)
            np.testing.assert_allclose(J.matrix, ref, rtol=0, atol=AGREEMENT)
            P = _reference(robot, v)
            np.testing.assert_allclose(J.rotations, P[:, :3, :3], rtol=0, atol=AGREEMENT)
            other = frames[1]
            ref_other = robot.layout.reference_jacobian(q, frame, other)
            np.testing.assert_allclose(J.to(other).matrix, ref_other, atol=1e-14)
            assert not J.matrix.flags.writeable


def test_jacobian_columns_are_central_differences_of_the_compiled_fk(panda):
    """v = J qdot: each column against (p(q + h e_k) - p(q - h e_k)) / 2h of fk itself."""
    v = panda.random_configuration(1, seed=17)[0] * 0.8
    J = panda.jacobian("panda_hand", v).matrix
    h = 1e-6
    for k in range(panda.dof):
        up, down = v.copy(), v.copy()
        up[k] += h
        down[k] -= h
        dp = panda.fk(up)["panda_hand"].translation - panda.fk(down)["panda_hand"].translation
        np.testing.assert_allclose(J[:3, k], dp / (2 * h), rtol=0, atol=1e-8)


def test_jacobian_errors_are_the_same_with_either_kernels(monkeypatch, panda):
    plain = _numpy_robot(monkeypatch, "panda")
    v = panda.values()
    bad = v.copy()
    bad[0] = 99.0
    calls = [
        lambda r: r.jacobian("panda_hnd", v),
        lambda r: r.jacobian("panda_hand", v, expressed_in="nowhere"),
        lambda r: r.jacobian("panda_hand", v, include_base=True),
        lambda r: r.jacobian("panda_hand", bad),
        lambda r: r.jacobian("panda_hand", {"panda_joint1": "0.1"}),
        lambda r: r.jacobian("panda_hand", v[:3]),
    ]
    before = [_outcome(lambda c=c: c(plain)) for c in calls]
    after = [_outcome(lambda c=c: c(panda)) for c in calls]
    assert after == before and all(b[0] != "ok" for b in before)


def test_a_robot_built_without_numba_computes_with_the_numpy_kernels(monkeypatch, panda):
    plain = _numpy_robot(monkeypatch, "panda")
    v = panda.random_configuration(1, seed=19)[0]
    np.testing.assert_allclose(plain.fk(v).matrices, panda.fk(v).matrices, rtol=0, atol=AGREEMENT)
    T, R = (
        plain.transform("panda_hand", "panda_link3", v),
        panda.transform("panda_hand", "panda_link3", v),
    )
    np.testing.assert_allclose(T.matrix, R.matrix, rtol=0, atol=AGREEMENT)
    J, K = plain.jacobian("panda_hand", v), panda.jacobian("panda_hand", v)
    np.testing.assert_allclose(J.matrix, K.matrix, rtol=0, atol=AGREEMENT)
    np.testing.assert_allclose(plain.at(v).matrices, panda.at(v).matrices, rtol=0, atol=AGREEMENT)
    # the choice is the robot's, made once: numba vanishing later changes nothing for it
    monkeypatch.setattr(backend, "numba_available", lambda: False)
    assert np.array_equal(
        panda.fk(v).matrices, panda.fk_batch(v[None], frames=panda.frame_names)[0]
    )
    with pytest.raises(kc.MissingDependencyError, match=r'backend="numba"\) needs numba'):
        plain.fk_batch(v[None], backend="numba")


def test_a_sensor_attached_after_a_query_is_served(panda):
    v = panda.random_configuration(1, seed=23)[0]
    panda.fk(v)
    before = panda.fk(v)
    T = kc.Transform.from_xyz_rpy(
        [0.01, 0.02, 0.1], [0.1, 0.0, 0.2], to_frame="panda_hand", from_frame="cam2"
    )
    panda.attach_sensor("cam2", parent="panda_hand", T_parent_sensor=T)
    after = panda.fk(v)
    assert "cam2" in after and "cam2" not in before
    np.testing.assert_allclose(after.matrices, _reference(panda, v), rtol=0, atol=AGREEMENT)
    expected = after["panda_hand"].matrix @ T.matrix
    np.testing.assert_allclose(after["cam2"].matrix, expected, rtol=0, atol=AGREEMENT)
    assert np.array_equal(panda.transform("panda_link0", "cam2", v).matrix, after["cam2"].matrix)


def test_states_from_the_kernels_equal_pinocchio_states(panda):
    v = panda.random_configuration(1, seed=29)[0]
    state = panda.at(v)
    assert np.array_equal(state.matrices, panda.fk(v).matrices)
    assert not state.matrices.flags.writeable
    names = panda.frame_names
    for a in names:
        for b in names:
            T, R = state.transform(a, b), _reference_transform(panda, a, b, v)
            np.testing.assert_allclose(T.matrix, R, rtol=0, atol=AGREEMENT)
    # the inverses the kernel stored are the inverses of the stored poses
    for a in names:
        I = state.transform(a, panda.base_frame).matrix @ state[a].matrix
        np.testing.assert_allclose(I, np.eye(4), rtol=0, atol=AGREEMENT)
    twin = pickle.loads(pickle.dumps(state))
    assert np.array_equal(twin.matrices, state.matrices)


def test_a_child_forked_while_another_thread_builds_a_plan_does_not_hang():
    """The layout caches' locks are fresh in a forked child (os.register_at_fork)."""
    script = textwrap.dedent(
        """
        import os, sys, threading
        import kinechain as kc
        from kinechain.batch import checks, plan
        from kinechain.batch import compiled_single as single
        kc.load("panda").fk()
        held, release = threading.Event(), threading.Event()
        def hold():
            with plan.PLANS.lock, single._PROGRAMS.lock, checks.BOUNDS.lock:
                held.set()
                release.wait()
        t = threading.Thread(target=hold)
        t.start()
        held.wait()
        pid = os.fork()
        if pid == 0:  # a new layout: its plans and programs are built under those locks
            robot = kc.load("ur5_camera")
            ok = robot.fk_batch(robot.values()[None]).shape[0] == 1
            ok &= "tool0" in robot.fk(robot.values())
            os._exit(0 if ok else 3)
        release.set()
        t.join()
        _, status = os.waitpid(pid, 0)
        sys.exit(os.waitstatus_to_exitcode(status))
        """
    )
    res = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr[-2000:]


def test_frames_that_are_not_names_never_reach_the_memo(panda):
    """A rejected frames list is not remembered, so it cannot break a later call."""
    Q = panda.values()[None]
    panda.fk_batch(Q)
    with pytest.raises(kc.FrameNotFoundError):
        panda.fk_batch(Q, frames=[np.array(["panda_hand", "panda_link1"])])
    assert panda.fk_batch(Q, frames=["panda_hand"]).shape == (1, 1, 4, 4)
    panda.fk_batch(Q, frames=["panda_link1"])
    with pytest.raises(kc.FrameNotFoundError):
        panda.fk_batch(Q, frames=[np.array(["panda_link1"])])


def test_the_kernels_follow_a_changed_drift_check_depth(monkeypatch, panda):
    from kinechain.batch import plan as plan_module

    v = panda.values()
    panda.fk(v)  # the memo now holds panda's program
    monkeypatch.setattr(plan_module, "DRIFT_CHECK_DEPTH", 2)
    assert single.program_for(panda.layout) is None  # deep enough for drift checks now
    M = panda.fk(v).matrices
    assert np.array_equal(M, fk_batch(panda, v[None], frames=panda.frame_names)[0])
    np.testing.assert_allclose(M, _reference(panda, v), rtol=0, atol=AGREEMENT)
    assert np.array_equal(panda.fk_batch(v[None]), fk_batch(panda, v[None]))


def test_a_kept_product_cannot_be_made_writeable_again(panda):
    state = panda.at(panda.random_configuration(1, seed=31)[0])
    for T in (state.transform("panda_hand", "panda_link3"), state["panda_hand"]):
        with pytest.raises(ValueError):
            T.matrix.setflags(write=True)
    with pytest.raises(ValueError):
        state.matrices.setflags(write=True)
    before = state.transform("panda_hand", "panda_link3").matrix.copy()
    assert np.array_equal(state.transform("panda_hand", "panda_link3").matrix, before)


def test_warm_up_compiles_every_kernel_a_query_uses_now():
    """``robot.warm_up()`` leaves no kernel to be compiled by a later call (every entry is the
    typed one, the dict entry of the robot's dof is tried) and returns its seconds; the
    numpy kernels have nothing to compile. The answers stay the kernels' own."""
    robot = kc.load("ur5_camera")
    took = robot.warm_up()
    assert isinstance(took, float) and took >= 0.0
    assert not any(isinstance(k, single._FirstUse) for k in single._KERNELS)
    assert robot.dof in single._ITEMS_TRIED
    from kinechain.batch.robot_kernels import kernels_for

    assert kernels_for("numpy").warm_up(robot.layout) == 0.0
    v = robot.random_configuration(seed=3)
    q = np.array([v[n] for n in robot.joint_names])
    np.testing.assert_allclose(robot.fk(q).matrices, _reference(robot, q), rtol=0, atol=AGREEMENT)
