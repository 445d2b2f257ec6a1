"""Bad input to kinechain.dataset is refused with a KinechainError naming the column, row
and fix, or reported per row where resolve_table's docs say so; never converted silently
(a string parsed, True read as 1, a complex number's imaginary part dropped), never a raw
OverflowError, TypeError or AttributeError."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("dask.dataframe")
pytest.importorskip("pyarrow")

import pandas as pd  # noqa: E402

import kinechain as kc  # noqa: E402
from kinechain.cli import main  # noqa: E402
from kinechain.dataset import (  # noqa: E402
    StateSpec,
    TableColumns,
    add_poses,
    fk_dask,
    resolve_rows,
    resolve_table,
    state_matrix,
)

JOINTS = [f"j{k}" for k in range(6)]
HUGE = 10**400  # an int beyond float64


@pytest.fixture(scope="module")
def so100():
    return kc.load("so100")


# ------------------------------------------------------------------ state columns
@pytest.mark.parametrize(
    ("row", "fragment"),
    [
        ([1j] * 6, "row 0 holds the complex number 1j; its imaginary part would be lost"),
        (np.full(6, 0.5 + 1j), "row 0 holds the complex number (0.5+1j)"),
        (["0.5"] * 6, "row 0 holds the string '0.5'; strings are never parsed as numbers"),
        ([True, 0, 0, 0, 0, 0], "row 0 holds the boolean True; numbers only, not True/False"),
        ([0.5, True, 0, 0, 0, 0], "row 0 holds the boolean True"),
        ([HUGE, 0, 0, 0, 0, 0], "row 0 holds an int of 1329 bits, beyond float64"),
        ([0, 0, [1, 2], 0, 0, 0], "row 0 holds a list, not a number"),
        (0.5, "row 0 holds the single number 0.5; every row needs a list of joint values"),
    ],
    ids=["complex", "complex-array", "str", "bool", "bool-in-floats", "huge", "nested", "scalar"],
)
def test_a_list_column_holds_real_numbers_only(ur5, row, fragment):
    df = pd.DataFrame({"s": [np.zeros(6), row]}).iloc[[1]]  # row label 1, position 0
    fragment = fragment.replace("row 0", "row 1")  # the label df.loc takes
    with pytest.raises(kc.ConfigurationError) as exc:
        add_poses(ur5, df, frames=["tool0"], columns=TableColumns(state_column="s"))
    assert f"state column 's': {fragment}" in str(exc.value)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        (1j, "joint column 'j0' must hold real numbers (int or float), got dtype complex128"),
        ("0.5", "joint column 'j0': row 0 holds the string '0.5'"),
        (True, "joint column 'j0' must hold real numbers (int or float), got dtype bool"),
        (HUGE, "joint column 'j0': row 0 holds an int of 1329 bits, beyond float64"),
    ],
    ids=["complex", "str", "bool", "huge"],
)
def test_joint_columns_hold_real_numbers_only(ur5, value, fragment):
    df = pd.DataFrame({c: [0.0] for c in JOINTS}).assign(j0=[value])
    with pytest.raises(kc.ConfigurationError) as exc:
        add_poses(ur5, df, frames=["tool0"], columns=TableColumns(joint_columns=JOINTS))
    assert fragment in str(exc.value)


def test_arrow_lists_of_booleans_or_strings_are_refused(so100):
    import pyarrow as pa

    spec = StateSpec.build(so100, TableColumns(state_column="s"))
    with pytest.raises(kc.ConfigurationError, match="got Arrow type list<item: bool>"):
        state_matrix(pa.table({"s": [[True] * 6]}), spec)
    with pytest.raises(kc.ConfigurationError, match="strings are never parsed"):
        state_matrix(pa.table({"s": [["1"] * 6]}), spec)
    assert state_matrix(pa.table({"s": [[1] * 6]}), spec).tolist() == [[1.0] * 6]


def test_state_choices_are_checked(so100):
    with pytest.raises(kc.ConfigurationError, match="state_names names 'gripper' twice"):
        StateSpec.build(
            so100, TableColumns(state_column="s", state_names=[*so100.joint_names, "gripper"])
        )
    with pytest.raises(kc.ConfigurationError, match="got the string 'abc'"):
        StateSpec.build(so100, TableColumns(state_column="s", state_names="abc"))
    with pytest.raises(kc.ConfigurationError, match="joint_columns must be a sequence of names"):
        StateSpec.build(so100, TableColumns(joint_columns=5))
    with pytest.raises(kc.ConfigurationError, match="degrees must be True or False, got 'no'"):
        StateSpec.build(so100, TableColumns(state_column="s", degrees="no"))


def test_degrees_convert_revolute_joints_only():
    """degrees=True scales revolute and continuous joints, never a prismatic one: Panda's
    finger (prismatic, metres) beside seven revolute joints (degrees), through a list
    column and through one column per joint. Expected values by hand: deg * pi / 180,
    and the left finger 0.02 m from the hand along the hand's y (the finger's axis)."""
    import math

    panda = kc.load("panda")
    assert [panda.joints[n].type for n in panda.joint_names] == ["revolute"] * 7 + ["prismatic"]
    deg = [10.0, -20.0, 30.0, -90.0, 15.0, 100.0, 45.0]
    finger = 0.02  # [m]
    rad = [d * math.pi / 180.0 for d in deg]
    df = pd.DataFrame({"s": [np.array([*deg, finger])]})
    spec = StateSpec.build(panda, TableColumns(state_column="s", degrees=True))
    assert spec.scale == (math.pi / 180.0,) * 7 + (1.0,)
    np.testing.assert_array_equal(state_matrix(df, spec)[0], [*rad, finger])
    cols = pd.DataFrame({f"c{k}": [v] for k, v in enumerate([*deg, finger])})
    by_joint = StateSpec.build(panda, TableColumns(joint_columns=list(cols.columns), degrees=True))
    np.testing.assert_array_equal(state_matrix(cols, by_joint)[0], [*rad, finger])
    out = add_poses(
        panda,
        df,
        frames=["panda_hand", "panda_leftfinger"],
        columns=TableColumns(state_column="s", degrees=True),
    )

    def pose(frame: str) -> kc.Transform:
        xyz = [out[f"{frame}.{c}"][0] for c in "xyz"]
        quat = [out[f"{frame}.{c}"][0] for c in ("qx", "qy", "qz", "qw")]
        return kc.Transform.from_xyz_quat(xyz, quat, to_frame=panda.base_frame, from_frame=frame)

    hand_finger = pose("panda_hand").inverse() @ pose("panda_leftfinger")
    assert hand_finger.translation[1] == pytest.approx(finger, abs=1e-12)
    assert pose("panda_hand").translation == pytest.approx(
        panda.fk(rad + [finger])["panda_hand"].translation, abs=1e-12
    )


# ------------------------------------------------------------------ not a table, not an array
def test_missing_or_wrong_arguments_are_kinechain_errors(ur5):
    with pytest.raises(kc.ConfigurationError, match="Q is None; pass joint values of shape"):
        fk_dask(ur5, None)
    with pytest.raises(kc.ConfigurationError, match=r"got \(6,\); for one configuration"):
        fk_dask(ur5, np.zeros(6))
    with pytest.raises(kc.ConfigurationError, match="Q must be real numbers"):
        fk_dask(ur5, [[0.0] * 6, [0.0] * 5])
    with pytest.raises(kc.ConfigurationError, match="Q must be real numbers, not True/False"):
        fk_dask(ur5, [[True, 0, 0, 0, 0, 0]])
    with pytest.raises(kc.ConfigurationError, match="frames must be a sequence of names"):
        fk_dask(ur5, np.zeros((2, 6)), frames=5)
    with pytest.raises(kc.ConfigurationError, match="kernel_threads must be a whole number"):
        fk_dask(ur5, np.zeros((2, 6)), kernel_threads="x")
    with pytest.raises(kc.ConfigurationError) as exc:
        add_poses(ur5, None, frames=["tool0"], columns=TableColumns(state_column="s"))
    assert "df (the table of joint states) must be a pandas or dask DataFrame, got NoneType" in str(
        exc.value
    )
    with pytest.raises(kc.ConfigurationError) as exc:
        resolve_table(
            ur5,
            [1, 2],
            sensor="wrist_camera",
            state=None,
            columns=TableColumns(joint_columns=JOINTS),
        )
    assert "df (the detections) must be a pandas or dask DataFrame, got list" in str(exc.value)


# ------------------------------------------------------------------ resolve_table
def _states(**columns) -> pd.DataFrame:
    d = {"episode_index": [0, 0], "timestamp": [0.0, 1.0], **{c: [0.0, 0.1] for c in JOINTS}}
    return pd.DataFrame({**d, **columns})


def _dets(**columns) -> pd.DataFrame:
    d = {"episode_index": [0], "timestamp": [0.5], "x": [0.1], "y": [0.0], "z": [1.0]}
    return pd.DataFrame({**d, **columns})


def _resolve(ur5, dets, states, target=None, **columns):
    columns = TableColumns(joint_columns=JOINTS, **columns)
    return resolve_table(
        ur5, dets, sensor="wrist_camera", state=states, columns=columns, target=target
    )


@pytest.mark.parametrize(
    ("dets", "states", "error", "fragment"),
    [
        ({}, {"timestamp": [True, True]}, kc.TimestampError,
         "state stamp column 'timestamp' (episode 0) must hold real numbers (int or float), "
         "got dtype bool"),
        ({}, {"timestamp": [0, HUGE]}, kc.TimestampError,
         "state stamp column 'timestamp' (episode 0): row 1 holds an int of 1329 bits"),
        ({}, {"timestamp": [0.0, np.nan]}, kc.TimestampError,
         "state stamp column 'timestamp' (episode 0): row 1 is nan; every joint state needs "
         "a finite stamp"),
        ({}, {"timestamp": ["0", "1"]}, kc.TimestampError, "row 0 holds the string '0'"),
        ({}, {"j0": [1j, 0]}, kc.ConfigurationError, "joint column 'j0' must hold real numbers"),
        ({}, {"episode_index": [0, np.nan]}, kc.ConfigurationError,
         "state episode column 'episode_index': row 1 has no episode (NaN or None)"),
        ({"x": [0.1 + 1j]}, {}, kc.ShapeError,
         "detection column 'x' must hold real numbers (int or float), got dtype complex128"),
        ({"x": ["0.1"]}, {}, kc.ShapeError, "detection column 'x': row 0 holds the string '0.1'"),
        ({"x": [HUGE]}, {}, kc.ShapeError, "detection column 'x': row 0 holds an int of 1329"),
        ({"timestamp": [True]}, {}, kc.TimestampError,
         "detection stamp column 'timestamp' must hold real numbers (int or float), got "
         "dtype bool"),
        ({"timestamp": ["0.5"]}, {}, kc.TimestampError,
         "detection stamp column 'timestamp': row 0 holds the string '0.5'"),
    ],
)  # fmt: skip
def test_resolve_table_refuses_values_that_are_not_real_numbers(ur5, dets, states, error, fragment):
    with pytest.raises(error) as exc:
        _resolve(ur5, _dets(**dets), _states(**states))
    assert fragment in str(exc.value)


def test_a_detection_without_an_episode_is_reported_per_row(ur5):
    """Such a row got NaN coordinates and error None: an unresolved row that said nothing."""
    dets = pd.concat([_dets(), _dets(episode_index=[np.nan]), _dets(episode_index=[None])])
    out = _resolve(ur5, dets.reset_index(drop=True), _states())
    assert pd.isna(out["error"][0]) and np.isfinite(out["world.x"][0])
    for i in (1, 2):
        assert out["error"][i].startswith("episode_index is missing (NaN or None)")
        assert np.isnan(out["world.x"][i]) and not out["trusted"][i]
    ints = _dets(episode_index=pd.array([pd.NA], dtype="Int64"))
    assert "is missing" in _resolve(ur5, ints, _states())["error"][0]


def test_a_state_table_error_names_the_episode_and_row(ur5):
    states = _states(timestamp=[0.5, 0.5])  # two different states at one stamp
    with pytest.raises(kc.TimestampError, match=r"state table \(episode 0\), row 1: stamp"):
        _resolve(ur5, _dets(), states)


def test_resolve_table_checks_the_target_even_when_no_row_is_inside(ur5):
    with pytest.raises(kc.FrameNotFoundError, match='Frame "nope"'):
        _resolve(ur5, _dets(timestamp=[5.0]), _states(), target="nope")
    with pytest.raises(kc.ConfigurationError, match="pass \\['x', 'y', 'z'\\]"):
        _resolve(ur5, _dets(), _states(), point_columns="xyz")


def test_columns_are_one_value(ur5):
    """The tables' columns are one TableColumns; anything else is refused naming the type."""
    df = pd.DataFrame({c: [0.0] for c in JOINTS})
    for call in (
        lambda c: add_poses(ur5, df, frames=["tool0"], columns=c),
        lambda c: resolve_table(ur5, _dets(), sensor="wrist_camera", state=_states(), columns=c),
    ):
        with pytest.raises(kc.ConfigurationError) as exc:
            call({"joint_columns": JOINTS})
        assert str(exc.value) == (
            "columns must be a TableColumns, e.g. columns=TableColumns(state_column="
            "'observation.state'), got dict"
        )
    out = add_poses(ur5, df, frames=["tool0"], columns=TableColumns(joint_columns=JOINTS))
    want = ur5.at(np.zeros(ur5.dof))["tool0"].translation  # joint columns hold 0.0
    np.testing.assert_allclose([out[f"tool0.{c}"][0] for c in "xyz"], want, atol=1e-12)


def test_resolve_rows_takes_points_and_stamps_strictly(ur5):
    buf = kc.StateBuffer(ur5)
    buf.add(0.0, np.zeros(6))
    buf.add(1.0, np.zeros(6))
    ok = resolve_rows(ur5, buf, [0.0, 0.0, 1.0], [0.5], sensor="wrist_camera")
    assert ok["error"] == [None]
    with pytest.raises(kc.ShapeError, match=r"must have shape \(3,\) or \(N, 3\), got \(6,\)"):
        resolve_rows(ur5, buf, [0.0, 0.0, 1.0, 0.0, 0.0, 1.0], [0.5, 0.6], sensor="wrist_camera")
    with pytest.raises(kc.ShapeError, match="complex128"):
        resolve_rows(ur5, buf, [[1j, 0.0, 1.0]], [0.5], sensor="wrist_camera")
    with pytest.raises(kc.ShapeError, match="not True/False"):
        resolve_rows(ur5, buf, [[True, 0.0, 1.0]], [0.5], sensor="wrist_camera")
    with pytest.raises(kc.ShapeError, match="got dtype object"):
        resolve_rows(ur5, buf, [[HUGE, 0.0, 1.0]], [0.5], sensor="wrist_camera")
    with pytest.raises(kc.TimestampError, match="stamps must be real numbers"):
        resolve_rows(ur5, buf, [[0.0, 0.0, 1.0]], [True], sensor="wrist_camera")


# ------------------------------------------------------------------ files
def test_an_unreadable_parquet_file_is_a_configuration_error(so100, tmp_path, capsys):
    (tmp_path / "in").mkdir()
    (tmp_path / "in" / "broken.parquet").write_text("not parquet")
    rc = main(["dataset", "poses", str(tmp_path / "in"), "--robot", "so100", "--frames",
               "gripper", "-o", str(tmp_path / "out")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and 'broken.parquet" is not a readable Parquet file' in err[0]
    from kinechain.dataset import poses_file

    spec = StateSpec.build(so100, TableColumns(state_column="observation.state"))
    with pytest.raises(kc.ConfigurationError, match="does not exist"):
        poses_file(str(tmp_path / "none.parquet"), str(tmp_path / "o.parquet"), so100,
                   ("gripper",), spec, True)  # fmt: skip


def test_pose_columns_and_threads_are_checked(so100):
    from kinechain.dataset import kernel_threads, plan_files, pose_columns

    M = kc.fk_batch(so100, np.zeros((2, 6)), frames=["gripper", "jaw"])
    with pytest.raises(kc.ShapeError, match=r"1 frame names for poses of 2 frames"):
        pose_columns(M, ["gripper"])  # a column of the jaw was silently dropped
    with pytest.raises(kc.ConfigurationError, match="kernel_threads must be a whole number"):
        with kernel_threads(2.5):
            pass
    spec = StateSpec.build(so100, TableColumns(state_column="observation.state"))
    with pytest.raises(kc.ConfigurationError, match="must be a path, got NoneType"):
        plan_files(None, "out", spec)
