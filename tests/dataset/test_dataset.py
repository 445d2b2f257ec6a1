"""kinechain.dataset: Dask results identical to the one-process calls they distribute.

Each comparison runs on the threaded scheduler and on a ``distributed.LocalCluster``
of two worker processes (the robot pickled to them); the reference is ``fk_batch`` or
``resolve`` with a ``StateBuffer`` in this process.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np
import pytest

import kinechain

pytest.importorskip("dask.dataframe")
pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

import dask  # noqa: E402
import dask.array as da  # noqa: E402
import dask.dataframe as dd  # noqa: E402
import pandas as pd  # noqa: E402

import kinechain as kc  # noqa: E402
from kinechain.cli import main  # noqa: E402
from kinechain.dataset import TableColumns, add_poses, fk_dask, resolve_table  # noqa: E402

FRAMES = ["gripper", "jaw"]


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0",
        silence_logs=logging.ERROR,
    ) as c:  # fmt: skip
        yield c


@pytest.fixture(params=["threads", "processes"])
def run(request, cluster):
    """``compute(x)`` on the threaded scheduler or on the 2-process cluster."""
    if request.param == "threads":
        yield lambda x: x.compute(scheduler="threads")
    else:
        from distributed import Client

        with Client(cluster) as client:
            yield lambda x: client.compute(x).result()


@pytest.fixture(scope="module")
def so100():
    return kc.load("so100")


def _states(robot, n: int, seed: int = 0) -> np.ndarray:
    return robot.random_configuration(n, seed=np.random.default_rng(seed))


def test_fk_dask_is_fk_batch(so100, run):
    Q = _states(so100, 3000)
    Qd = da.from_array(Q, chunks=(700, 3))  # the dof axis split on purpose
    out = fk_dask(so100, Qd, frames=FRAMES)
    assert out.shape == (3000, 2, 4, 4) and out.chunks[0] == (700, 700, 700, 700, 200)
    assert out.chunks[1:] == ((2,), (4,), (4,)) and out.dtype == np.float64
    got = run(out)
    assert np.array_equal(got, kc.fk_batch(so100, Q, frames=FRAMES))


def test_fk_dask_builds_lazily_and_raises_when_computed(so100):
    Q = _states(so100, 100)
    Q[57, 1] = 10.0  # far beyond shoulder_lift's limits
    out = fk_dask(so100, da.from_array(Q, chunks=50), frames=["gripper"])  # nothing runs here
    with pytest.raises(
        kc.JointLimitError, match='row 7: joint "shoulder_lift" = 10 is outside'
    ):  # row 57 is row 7 of chunk 1
        out.compute(scheduler="sync")


def test_fk_dask_refuses_bad_input(so100):
    with pytest.raises(kc.ConfigurationError, match=r"shape \(N, 6\)"):
        fk_dask(so100, da.zeros((10, 5), chunks=5))
    with pytest.raises(kc.FrameNotFoundError, match="gripper"):
        fk_dask(so100, da.zeros((10, 6), chunks=5), frames=["griper"])
    with pytest.raises(kc.ConfigurationError, match=r"pass \['gripper'\]"):
        fk_dask(so100, da.zeros((10, 6), chunks=5), frames="gripper")


def _episodes_table(robot, per_episode=(400, 700, 900), seed=1) -> pd.DataFrame:
    rows = []
    rng = np.random.default_rng(seed)
    for e, n in enumerate(per_episode):
        Q = robot.random_configuration(n, seed=rng)
        for i in range(n):
            rows.append(
                {"episode_index": e, "frame_index": i, "timestamp": i / 30.0,
                 "observation.state": Q[i].astype(np.float32)}
            )  # fmt: skip
    return pd.DataFrame(rows)


def _check_pose_columns(robot, df: pd.DataFrame, Q: np.ndarray) -> None:
    M = kc.fk_batch(robot, Q, frames=FRAMES)
    for k, f in enumerate(FRAMES):
        for i, a in enumerate("xyz"):
            assert np.array_equal(df[f"{f}.{a}"].to_numpy(), M[:, k, i, 3])
        q = df[[f"{f}.qx", f"{f}.qy", f"{f}.qz", f"{f}.qw"]].to_numpy()
        assert (q[:, 3] >= 0).all()
        for r in (0, 17, len(df) - 1):  # Transform's own quaternion, bit for bit
            T = kc.Transform(M[r, k, :3, :3], M[r, k, :3, 3], to_frame="base", from_frame=f)
            assert np.array_equal(q[r], T.quaternion_xyzw())
        # and the quaternion rotates as the matrix does (closed-form conversion)
        x, y, z, w = q.T
        R = np.stack(
            [
                np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
            ],
            1,
        )
        np.testing.assert_allclose(R, M[:, k, :3, :3], atol=1e-12)


def test_add_poses_is_fk_batch(so100, run):
    pdf = _episodes_table(so100)
    with dask.config.set({"dataframe.convert-string": False}):  # keep the list column
        ddf = dd.from_pandas(pdf, npartitions=3)
    out = add_poses(
        so100, ddf, frames=FRAMES, columns=TableColumns(state_column="observation.state")
    )
    assert out.npartitions == 3
    assert list(out.columns[: len(pdf.columns)]) == list(pdf.columns)
    assert list(out.columns[len(pdf.columns) :])[:7] == [
        f"gripper.{c}" for c in kc.dataset.POSE_FIELDS
    ]
    got = run(out)
    Q = np.stack(pdf["observation.state"].to_numpy()).astype(np.float64)
    _check_pose_columns(so100, got, Q)
    assert got["frame_index"].tolist() == pdf["frame_index"].tolist()


def test_add_poses_joint_columns_in_degrees(so100):
    Q = _states(so100, 500, seed=3)
    pdf = pd.DataFrame(np.degrees(Q), columns=[f"j{k}" for k in range(6)])
    out = add_poses(
        so100,
        pdf,
        frames=FRAMES,
        columns=TableColumns(joint_columns=list(pdf.columns), degrees=True),
    )
    M = kc.fk_batch(so100, Q, frames=FRAMES)
    np.testing.assert_allclose(out["gripper.x"], M[:, 0, 0, 3], atol=1e-12)
    np.testing.assert_allclose(out["jaw.z"], M[:, 1, 2, 3], atol=1e-12)
    assert "gripper.x" not in pdf.columns  # the caller's frame is untouched


def test_add_poses_refuses_bad_tables(so100):
    pdf = _episodes_table(so100, per_episode=(5,))
    with pytest.raises(kc.ConfigurationError, match="'observation.stat' is not a column"):
        add_poses(so100, pdf, frames=FRAMES, columns=TableColumns(state_column="observation.stat"))
    with pytest.raises(kc.ConfigurationError, match="not both and not neither"):
        add_poses(so100, pdf, frames=FRAMES, columns=TableColumns())
    bad = pdf.copy()
    bad.at[3, "observation.state"] = np.zeros(5)
    with pytest.raises(kc.ConfigurationError, match="row 3 holds 5 values, expected 6"):
        add_poses(so100, bad, frames=FRAMES, columns=TableColumns(state_column="observation.state"))
    with dask.config.set({"dataframe.convert-string": True}):
        as_text = dd.from_pandas(pdf, npartitions=1)
    with pytest.raises(kc.ConfigurationError, match="holds strings"):
        add_poses(
            so100, as_text, frames=FRAMES, columns=TableColumns(state_column="observation.state")
        ).compute()
    done = add_poses(
        so100, pdf, frames=["gripper"], columns=TableColumns(state_column="observation.state")
    )
    with pytest.raises(kc.ConfigurationError, match="already has pose column"):
        add_poses(
            so100, done, frames=["gripper"], columns=TableColumns(state_column="observation.state")
        )


def test_missing_dependency_names_the_extra(so100, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.array", None)
    with pytest.raises(kc.MissingDependencyError, match=r'pip install "kinechain\[dataset\]"'):
        fk_dask(so100, np.zeros((3, 6)))


# ------------------------------------------------------------------ resolve_table
def _resolve_tables(robot, seed=5):
    """Two episodes over the same stamps [0, 1] s with different motions, and detections."""
    rng = np.random.default_rng(seed)
    states, dets = [], []
    for e in range(2):
        q0, w = robot.random_configuration(1, seed=rng)[0] * 0.5, rng.uniform(-0.5, 0.5, robot.dof)
        for i in range(51):
            t = i / 50.0
            states.append(
                {
                    "episode_index": e,
                    "timestamp": t,
                    **{f"j{k}": v for k, v in enumerate(q0 + w * t)},
                }
            )
        t = rng.uniform(0.0, 1.0, 300)
        t[:3] = (0.5, 1.0, 0.0)  # on samples and at both ends
        if e == 1:
            t[3] = 1.05  # after this episode's last state: reported, not interpolated
        p = rng.uniform(-0.5, 0.5, (300, 3)) + (0, 0, 1.0)
        for i in range(300):
            dets.append(
                {
                    "id": len(dets),
                    "episode_index": e,
                    "timestamp": t[i],
                    "x": p[i, 0],
                    "y": p[i, 1],
                    "z": p[i, 2],
                }
            )
    return pd.DataFrame(states), pd.DataFrame(dets)


def _reference(robot, states: pd.DataFrame, dets: pd.DataFrame, e: int):
    buf = kc.StateBuffer(robot, window=5.0)
    st = states[states.episode_index == e]
    for _, row in st.iterrows():
        buf.add(row.timestamp, [row[f"j{k}"] for k in range(robot.dof)])
    d = dets[(dets.episode_index == e) & (dets.timestamp <= buf.latest)]
    res = kinechain.resolve(buf.at(d.timestamp.to_numpy()), d[["x", "y", "z"]].to_numpy(), sensor="wrist_camera")  # fmt: skip
    return d.id.to_numpy(), res


def test_resolve_table_is_resolve_with_a_state_buffer(ur5, run):
    states, dets = _resolve_tables(ur5)
    cols = [f"j{k}" for k in range(ur5.dof)]
    out = resolve_table(
        ur5,
        dd.from_pandas(dets, npartitions=2),
        sensor="wrist_camera",
        state=dd.from_pandas(states, npartitions=3),
        columns=TableColumns(joint_columns=cols),
    )
    got = run(out).sort_values("id").set_index("id")
    assert len(got) == len(dets)
    for e in range(2):
        ids, res = _reference(ur5, states, dets, e)
        g = got.loc[ids]
        assert np.array_equal(g[["world.x", "world.y", "world.z"]].to_numpy(), res.points)
        assert np.array_equal(g["gap"].to_numpy(), res.gap)
        assert g["round_trip_error"].max() == pytest.approx(
            res.round_trip_error, rel=1e-9, abs=1e-20
        )
        assert g["trusted"].all() and g["error"].isna().all()
    late = got.loc[got.error.notna()]
    assert len(late) == 1 and late.episode_index.iloc[0] == 1
    assert "lookup would require extrapolation 50.000 ms into the future" in late.error.iloc[0]
    assert np.isnan(late["world.x"].iloc[0]) and late.gap.iloc[0] == pytest.approx(0.05)


def test_resolve_table_pandas_keeps_row_order(ur5):
    states, dets = _resolve_tables(ur5, seed=6)
    out = resolve_table(
        ur5,
        dets,
        sensor="wrist_camera",
        state=states,
        columns=TableColumns(joint_columns=[f"j{k}" for k in range(6)]),
    )
    assert out["id"].tolist() == dets["id"].tolist()
    ids, res = _reference(ur5, states, dets, 0)
    assert np.array_equal(
        out.set_index("id").loc[ids, ["world.x", "world.y", "world.z"]].to_numpy(), res.points
    )


def test_resolve_table_refuses_bad_input(ur5):
    states, dets = _resolve_tables(ur5)
    cols = [f"j{k}" for k in range(6)]
    with pytest.raises(kc.SensorError, match="wrist_camera"):
        resolve_table(
            ur5, dets, sensor="wrist_cam", state=states, columns=TableColumns(joint_columns=cols)
        )
    with pytest.raises(kc.ConfigurationError, match="detection column 'stamp' is not a column"):
        resolve_table(
            ur5,
            dets,
            sensor="wrist_camera",
            state=states,
            columns=TableColumns(joint_columns=cols, stamp_column="stamp"),
        )


# --------------------------------------------------------------------------- CLI
def _write_dataset(root, robot) -> pd.DataFrame:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pdf = _episodes_table(robot, per_episode=(300, 200, 250))
    for e, part in pdf.groupby("episode_index"):
        path = root / "data" / "chunk-000" / f"episode_{e:06d}.parquet"
        path.parent.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pandas(part.reset_index(drop=True), preserve_index=False)
        pq.write_table(
            table.replace_schema_metadata({**table.schema.metadata, b"huggingface": b"{}"}), path
        )
    return pdf


@pytest.mark.parametrize("where", ["threads", "cluster"])
def test_cli_dataset_poses(so100, tmp_path, capsys, cluster, where):
    import pyarrow.parquet as pq

    pdf = _write_dataset(tmp_path / "in", so100)
    extra = [] if where == "threads" else ["--scheduler", cluster.scheduler_address]
    rc = main(["dataset", "poses", str(tmp_path / "in"), "--robot", "so100", "--state-column",
               "observation.state", "--frames", "gripper,jaw", "-o", str(tmp_path / "out"), *extra])  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "rows/s" in cap.out and "750 rows in 3 file(s)" in cap.out
    assert "3/3 files" in cap.err and "first call" in cap.err
    outs = sorted((tmp_path / "out").rglob("*.parquet"))
    assert [p.relative_to(tmp_path / "out") for p in outs] == [
        p.relative_to(tmp_path / "in") for p in sorted((tmp_path / "in").rglob("*.parquet"))
    ]
    for e, path in enumerate(outs):
        table = pq.read_table(path)
        src = pq.read_table(tmp_path / "in" / path.relative_to(tmp_path / "out"))
        assert table.schema.metadata[b"huggingface"] == b"{}"
        assert table.select(src.column_names).equals(src)  # original columns kept
        part = table.to_pandas()
        Q = np.stack(part["observation.state"].to_numpy()).astype(np.float64)
        _check_pose_columns(so100, part, Q)
        assert len(part) == (pdf.episode_index == e).sum()


def test_cli_dataset_poses_user_errors(so100, tmp_path, capsys):
    _write_dataset(tmp_path / "in", so100)
    rc = main(["dataset", "poses", str(tmp_path / "in"), "--robot", "so100", "--state-column",
               "state", "--frames", "gripper", "-o", str(tmp_path / "out")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "has no column 'state'" in err[0]
    rc = main(["dataset", "poses", str(tmp_path / "nothing"), "--robot", "so100", "--frames",
               "gripper", "-o", str(tmp_path / "out")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "no Parquet files" in err[0]
    rc = main(["dataset", "poses", str(tmp_path / "in"), "--robot", "so100", "--frames",
               "gripper", "-o", str(tmp_path / "in")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "would overwrite its input" in err[0]


def test_fk_dask_takes_a_numpy_array(so100):
    # a numpy Q is wrapped in one dask array, chunked along N
    Q = _states(so100, 64)
    with dask.config.set(scheduler="threads"):
        got = fk_dask(so100, Q, frames=["gripper"]).compute()
    assert np.array_equal(got, kc.fk_batch(so100, Q, frames=["gripper"]))


def test_lerobot_example_adds_the_poses_fk_gives(so100, tmp_path):
    import importlib.util
    import re
    import subprocess

    import pyarrow.parquet as pq

    path = Path(__file__).resolve().parents[2] / "examples" / "lerobot_poses.py"
    kept = tmp_path / "kept"
    out = subprocess.run(
        [sys.executable, str(path), "--episodes", "2", "--frames-per-episode", "40",
         "--out", str(kept)],
        capture_output=True, text=True, check=True, timeout=120,
    ).stdout  # fmt: skip
    assert "80 rows in 2 file(s)" in out and "rows/s" in out
    # the dataset and its poses stay, for the command to be tried by hand
    for part in ("data", "data_with_poses"):
        assert len(list((kept / part / "chunk-000").glob("episode_*.parquet"))) == 2
    assert f"kept {kept}" in out
    # the same dataset built here: episode 1's first state through fk, in degrees
    spec = importlib.util.spec_from_file_location("lerobot_poses", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.build_dataset(tmp_path, 2, 40)
    state = pq.read_table(tmp_path / "data/chunk-000/episode_000001.parquet")["observation.state"]
    q = np.radians(np.asarray(state[0].as_py(), dtype=np.float64))
    T = so100.fk(q)["gripper"]
    line = next(l for l in out.splitlines() if l.startswith("chunk-000/episode_000001"))
    xyz = [float(v) for v in re.search(r"at \(([^)]*)\)", line).group(1).split(",")]
    np.testing.assert_allclose(xyz, T.translation, atol=6e-5)


def test_cli_dataset_poses_on_a_scheduler_without_workers(so100, tmp_path, capsys):
    """No worker: the message was distributed's own "No valid workers found"."""
    from distributed import LocalCluster

    _write_dataset(tmp_path / "in", so100)
    with LocalCluster(n_workers=0, processes=False, dashboard_address=":0",
                      silence_logs=logging.ERROR) as empty:  # fmt: skip
        rc = main(["dataset", "poses", str(tmp_path / "in"), "--robot", "so100", "--frames",
                   "gripper", "-o", str(tmp_path / "out"), "--scheduler",
                   empty.scheduler_address])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "the Dask scheduler has no workers" in err[-1]


def test_a_scheduler_address_dask_cannot_parse_is_one_line(so100, tmp_path, capsys):
    """``--scheduler '::::'`` was distributed's raw ValueError and a traceback."""
    _write_dataset(tmp_path / "in", so100)
    for bad in ("::::", "localhost", "foo://host:1"):
        rc = main(["dataset", "poses", str(tmp_path / "in"), "--robot", "so100", "--frames",
                   "gripper", "-o", str(tmp_path / "out"), "--scheduler", bad])  # fmt: skip
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1, err
        assert err[0].startswith(f"kinechain dataset poses: error: argument --scheduler: {bad!r}")
        assert "is not a Dask scheduler address" in err[0] and "such as tcp://" in err[0]
    assert not (tmp_path / "out").exists()


def test_an_empty_data_or_output_path_is_refused(so100, tmp_path, capsys, monkeypatch):
    """``-o ''`` and an empty DATA were read as the current directory (the outputs landed
    there, or every Parquet file below it was read)."""
    from kinechain.dataset import plan_files
    from kinechain.dataset.states import StateSpec

    _write_dataset(tmp_path / "in", so100)
    monkeypatch.chdir(tmp_path)
    cases = [("in", "", "argument -o/--output: an empty path, which would mean the current "
              "directory; give an output directory"),
             ("", "out", "argument DATA_DIR_OR_GLOB: an empty path, which would mean the "
              "current directory")]  # fmt: skip
    for data, out, fragment in cases:
        rc = main(["dataset", "poses", data, "--robot", "so100", "--frames", "gripper", "-o", out])
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2 and len(err) == 1 and fragment in err[0], err
    rc = main(["log", "resolve", "x.mcap", "--robot", "ur5_camera", "--sensor", "wrist_camera",
               "--detections", "/d", "-o", ""])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "argument -o/--output: an empty path" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]  # nothing written here
    spec = StateSpec.build(so100, TableColumns(state_column="observation.state"))
    with pytest.raises(kc.ConfigurationError, match="^data is an empty path, which would mean"):
        plan_files("", "out", spec)
    with pytest.raises(kc.ConfigurationError, match="^out_dir is an empty path, which would"):
        plan_files("in", "", spec)


def test_dask_worker_tracebacks_stay_out_of_the_one_line_error(so100, tmp_path):
    """A task's error printed distributed's "Compute Failed" block with its traceback before
    the CLI's line; now only the line, and ``--debug``'s traceback holds the block (a note).
    A child process: distributed installs its stderr handler outside pytest only."""
    import subprocess

    import pyarrow as pa
    import pyarrow.parquet as pq

    _write_dataset(tmp_path / "in", so100)
    for path in (tmp_path / "in").rglob("*.parquet"):  # 9 rad: beyond every so100 limit
        n = pq.read_metadata(path).num_rows
        pq.write_table(pa.table({c: np.full(n, 9.0) for c in "abcdef"}), path)
    argv = [sys.executable, "-m", "kinechain", "dataset", "poses", str(tmp_path / "in"),
            "--robot", "so100", "--frames", "gripper", "-o", str(tmp_path / "out"),
            "--joint-columns", "a,b,c,d,e,f"]  # fmt: skip
    for where in ([], ["--workers", "1"]):  # threads here, or a worker process
        run = subprocess.run([*argv, *where], capture_output=True, text=True, timeout=120)
        err = run.stderr.strip().splitlines()
        assert run.returncode == 2, run.stderr
        assert err[-1].startswith("kinechain dataset: error: ") and "outside its limits" in err[-1]
        assert not [line for line in err if "Compute Failed" in line or "Traceback" in line], err
        assert not [line for line in err if "distributed." in line], err
    debug = subprocess.run([*argv, "--debug"], capture_output=True, text=True, timeout=120)
    assert "Traceback" in debug.stderr and "kinechain.errors.JointLimitError" in debug.stderr
    assert "Dask's log during the run:" in debug.stderr
    assert "distributed.worker - ERROR - Compute Failed" in debug.stderr
