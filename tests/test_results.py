"""Results people can use: the labelled accessors of ``SimResult`` and ``BatchResult``, the
DataFrame views, the table formats of ``analysis.formats`` and a batch's summary table, each
checked against a computation of its own (columns looked up by their names in
``layout.STATE_NAMES`` and friends, numpy RMSEs, scipy rotations), not against the constants
the code under test uses."""

from __future__ import annotations

import dataclasses
import math
import re
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotorlab import layout as L
from rotorlab.analysis import formats
from rotorlab.analysis.metrics import compute_metrics
from rotorlab.frames import quat_to_euler
from rotorlab.scenarios.scenario import load_scenario
from rotorlab.sim.batch import prepare_batch, random_targets, simulate_batch
from rotorlab.sim.closed_loop import LIM_SUMMARY_EVERY
from rotorlab.sim.results import AUX_NAMES, BatchResult, SimResult, Status
from rotorlab.sim.simulate import limits_vector, simulate

# every accessor with the names of its columns, spelled out here, looked up in the layout
STATE_GROUPS = {
    "position": ["x", "y", "z"],
    "velocity": ["vx", "vy", "vz"],
    "quaternion": ["qw", "qx", "qy", "qz"],
    "body_rates": ["p", "q", "r"],
    "rotor_speed": ["n1", "n2", "n3", "n4"],
    "tilt": ["alpha1", "alpha2", "alpha3", "alpha4"],
    "tilt_rate": ["alpha_dot1", "alpha_dot2", "alpha_dot3", "alpha_dot4"],
}
COMMAND_GROUPS = {
    "rotor_speed_cmd": ["n1_cmd", "n2_cmd", "n3_cmd", "n4_cmd"],
    "tilt_cmd": ["alpha1_cmd", "alpha2_cmd", "alpha3_cmd", "alpha4_cmd"],
}
REFERENCE_GROUPS = {
    "position_ref": ["x_ref", "y_ref", "z_ref"],
    "velocity_ref": ["vx_ref", "vy_ref", "vz_ref"],
    "acceleration_ref": ["ax_ref", "ay_ref", "az_ref"],
    "euler_ref": ["phi_ref", "theta_ref", "psi_ref"],
    "euler_rate_ref": ["phi_dot_ref", "theta_dot_ref", "psi_dot_ref"],
    "euler_acc_ref": ["phi_ddot_ref", "theta_ddot_ref", "psi_ddot_ref"],
}
GROUPS = [("x", L.STATE_NAMES, STATE_GROUPS), ("u", L.COMMAND_NAMES, COMMAND_GROUPS),
          ("r", L.REFERENCE_NAMES, REFERENCE_GROUPS)]

# trajectory.csv's columns as they were before columns() took its groups from the layout
CSV_COLUMNS = (["t", "x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r",
                "qw", "qx", "qy", "qz", "n1", "n2", "n3", "n4", "alpha1", "alpha2", "alpha3",
                "alpha4", "alpha_dot1", "alpha_dot2", "alpha_dot3", "alpha_dot4"]
               + COMMAND_GROUPS["rotor_speed_cmd"] + COMMAND_GROUPS["tilt_cmd"]
               + [n for g in REFERENCE_GROUPS.values() for n in g])


@pytest.fixture(scope="module")
def lqr_run() -> SimResult:
    return simulate(load_scenario("tilt-stabilize", ["duration=1.0"]), progress=False)


@pytest.fixture(scope="module")
def smc_run() -> SimResult:
    # a moving reference: velocity, acceleration references not zero
    return simulate(load_scenario("smc-helix", duration=2.0), progress=False)


def _by_name(rec: np.ndarray, layout_names: tuple[str, ...], names: list[str]) -> np.ndarray:
    return rec[..., [layout_names.index(n) for n in names]]


def _euler_scipy(q: np.ndarray) -> np.ndarray:
    """ZYX Euler angles [phi, theta, psi] of [w, x, y, z] quaternions, by scipy."""
    zyx = Rotation.from_quat(np.column_stack([q[:, 1:], q[:, :1]])).as_euler("ZYX")
    return zyx[:, ::-1]


# ----------------------------------------------------------------------------- accessors


@pytest.mark.parametrize("run", ["lqr_run", "smc_run"])
def test_every_accessor_is_the_columns_its_layout_names_give(run, request):
    res = request.getfixturevalue(run)
    covered = {"x": [], "u": [], "r": []}
    for array, layout_names, groups in GROUPS:
        rec = getattr(res, array)
        for accessor, names in groups.items():
            got = getattr(res, accessor)
            np.testing.assert_array_equal(got, _by_name(rec, layout_names, names), accessor)
            assert got.shape == (len(res.t), len(names))
            covered[array] += [layout_names.index(n) for n in names]
    # together the groups name every column of x, u and r exactly once
    assert sorted(covered["x"]) == list(range(L.NX))
    assert sorted(covered["u"]) == list(range(L.NU))
    assert sorted(covered["r"]) == list(range(L.NR))
    # the references really move in the helix: the accessors are not all zeros
    if run == "smc_run":
        assert np.abs(res.velocity_ref).max() > 0.1 and np.abs(res.acceleration_ref).max() > 0


def test_euler_is_quat_to_euler_of_each_sample_and_scipys_zyx_angles(lqr_run):
    res = lqr_run
    q = _by_name(res.x, L.STATE_NAMES, STATE_GROUPS["quaternion"])
    one_by_one = np.array([quat_to_euler(*row) for row in q])
    np.testing.assert_array_equal(res.euler, one_by_one)
    np.testing.assert_allclose(res.euler, _euler_scipy(q), rtol=0, atol=1e-12)
    assert np.abs(res.euler).max() > 0.1


def test_diagnostics_by_name_follow_the_controllers_names(lqr_run, smc_run):
    for res, kind in ((lqr_run, "lqr"), (smc_run, "smc")):
        assert res.aux_names == AUX_NAMES[kind] + L.ALLOC_NAMES
        for i, name in enumerate(AUX_NAMES[kind] + L.ALLOC_NAMES):
            np.testing.assert_array_equal(res.diagnostic(name), res.aux[:, i])
    assert smc_run.diagnostic("lyapunov_V").shape == (len(smc_run.t),)
    assert np.all(smc_run.diagnostic("lyapunov_V") >= 0.0)
    with pytest.raises(KeyError, match="lyapunov_V"):
        lqr_run.diagnostic("lyapunov_V")   # the message lists what there is instead...
    with pytest.raises(KeyError, match="Fz_cmd"):
        lqr_run.diagnostic("nope")         # ... the LQR's names


def test_names_supplied_for_the_diagnostics_name_their_columns_everywhere(lqr_run):
    # what a controller plug-in would do: give its own aux names
    mine = tuple(f"d{i}" for i in range(L.NAUX))
    res = dataclasses.replace(lqr_run, aux_names=mine)
    np.testing.assert_array_equal(res.diagnostic("d2"), lqr_run.aux[:, 2])
    names, _ = res.columns()
    assert names[-L.NREC_AUX:-L.NALLOC] == list(mine)
    assert names[-L.NALLOC:] == list(L.ALLOC_NAMES)   # the allocation's follow
    with pytest.raises(ValueError, match="aux_names"):
        dataclasses.replace(lqr_run, aux_names=("too", "few"))


@pytest.mark.parametrize("run", ["lqr_run", "smc_run"])
def test_columns_are_the_trajectory_csv_columns_from_the_named_accessors(run, request):
    res = request.getfixturevalue(run)
    names, table = res.columns()
    assert names == CSV_COLUMNS + list(res.aux_names)
    assert table.shape == (len(res.t), len(names))
    np.testing.assert_array_equal(table[:, 0], res.t)
    np.testing.assert_array_equal(table[:, names.index("phi"):names.index("psi") + 1],
                                  res.euler)
    for array, layout_names, _ in GROUPS:
        for j, n in enumerate(layout_names):
            np.testing.assert_array_equal(table[:, names.index(n)], getattr(res, array)[:, j])
    for j, n in enumerate(res.aux_names):
        np.testing.assert_array_equal(table[:, names.index(n)], res.aux[:, j])


def test_to_pandas_is_the_columns_table_indexed_by_time(smc_run):
    pd = pytest.importorskip("pandas")
    names, table = smc_run.columns()
    df = smc_run.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df.index.name == "t" and list(df.columns) == names[1:]
    np.testing.assert_array_equal(df.index.to_numpy(), smc_run.t)
    np.testing.assert_array_equal(df.to_numpy(), table[:, 1:])
    np.testing.assert_array_equal(df["lyapunov_V"].to_numpy(), smc_run.diagnostic("lyapunov_V"))


def test_to_pandas_without_pandas_says_which_extra_to_install(lqr_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)   # import pandas -> ImportError
    with pytest.raises(ImportError) as e:
        lqr_run.to_pandas()
    assert str(e.value) == "to_pandas needs pandas: pip install 'rotorlab[pandas]'"


# ----------------------------------------------------------------------------- formats


def _special_table() -> tuple[list[str], np.ndarray]:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(7, 4)) * 10.0 ** rng.integers(-300, 300, size=(7, 4))
    a[0] = [np.nan, np.inf, -np.inf, -0.0]
    a[1] = [5e-324, np.finfo(float).max, 0.1 + 0.2, 1.0 / 3.0]
    a[2] = [0.005, 2.0 ** -1074, -(2.0 ** 1023), 123456789012345678.0]
    return ["t", "x_ref", "alpha_dot1", "lyapunov_V"], a


def _assert_bit_equal(a: np.ndarray, b: np.ndarray, nan_sign_kept: bool) -> None:
    assert a.dtype == b.dtype == np.float64 and a.shape == b.shape
    nan = np.isnan(a)
    np.testing.assert_array_equal(np.isnan(b), nan)
    if nan_sign_kept:
        np.testing.assert_array_equal(a.view(np.uint64), b.view(np.uint64))
    else:
        np.testing.assert_array_equal(a.view(np.uint64)[~nan], b.view(np.uint64)[~nan])


@pytest.mark.parametrize("fmt", formats.FORMATS)
def test_each_format_gives_back_the_table_bit_for_bit(fmt, tmp_path, smc_run):
    if fmt == "parquet":
        pytest.importorskip("pyarrow")
    for stem, (names, table) in (("run", smc_run.columns()), ("special", _special_table()),
                                 ("empty", (["a", "b"], np.zeros((0, 2))))):
        path = formats.write_table(names, table, tmp_path / stem, fmt)
        assert path == str(tmp_path / f"{stem}.{fmt}")
        got_names, got = formats.read_table(path)
        assert got_names == list(names)
        # CSV writes every NaN as "nan" (its sign and payload are not kept)
        _assert_bit_equal(np.asarray(table, dtype=np.float64), got, nan_sign_kept=fmt != "csv")


def test_csv_writes_the_shortest_exact_decimal_of_each_value(tmp_path):
    path = formats.write_table(["t", "x"], np.array([[0.005, 0.1 + 0.2], [np.nan, -0.0]]),
                               tmp_path / "a", "csv")
    assert open(path).read() == "t,x\n0.005,0.30000000000000004\nnan,-0.0\n"


def test_npz_is_one_array_per_column_name(tmp_path, lqr_run):
    names, table = lqr_run.columns()
    with np.load(formats.write_table(names, table, tmp_path / "a", "npz")) as z:
        assert z.files == names
        for j, n in enumerate(names):
            np.testing.assert_array_equal(z[n], table[:, j])
    # names that numpy.savez would take for its own keyword arguments are columns too
    path = formats.write_table(["file", "allow_pickle"], np.ones((2, 2)), tmp_path / "b", "npz")
    assert formats.read_table(path)[0] == ["file", "allow_pickle"]


def test_mat_variables_are_valid_matlab_identifiers_by_the_documented_mapping(tmp_path):
    from scipy.io import loadmat

    names = ["t", "1st", "a-b", "end", "column_names", "a b", "_x", "x" * 70, "x" * 70 + "y",
             "a_b", "phi_ddot_ref"]
    want = ["t", "c_1st", "a_b", "end_", "column_names_2", "a_b_2", "c__x", "x" * 63,
            "x" * 61 + "_2", "a_b_3", "phi_ddot_ref"]
    assert formats.matlab_names(names) == want
    for v in want:
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,62}", v)
    table = np.arange(3.0 * len(names)).reshape(3, -1)
    path = formats.write_table(names, table, tmp_path / "m", "mat")
    m = loadmat(path)
    for j, v in enumerate(want):
        assert m[v].shape == (3, 1)                      # column vectors, as in MATLAB
        np.testing.assert_array_equal(m[v][:, 0], table[:, j])
    got_names, got = formats.read_table(path)
    assert got_names == names
    np.testing.assert_array_equal(got, table)


def test_parquet_columns_are_doubles_named_by_the_columns(tmp_path, lqr_run):
    pq = pytest.importorskip("pyarrow.parquet")
    names, table = lqr_run.columns()
    t = pq.read_table(formats.write_table(names, table, tmp_path / "a", "parquet"))
    assert t.column_names == names and {str(f.type) for f in t.schema} == {"double"}


def test_parquet_without_pyarrow_says_which_extra_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    with pytest.raises(ImportError) as e:
        formats.write_table(["a"], np.zeros((1, 1)), tmp_path / "a", "parquet")
    assert str(e.value) == "parquet needs pyarrow: pip install 'rotorlab[pandas]'"
    assert not (tmp_path / "a.parquet").exists()


@pytest.mark.parametrize("names, table, match", [
    (["a", "a"], np.zeros((1, 2)), "unique"),
    (["a", "b"], np.zeros((1, 3)), "shape"),
    (["a,b"], np.zeros((1, 1)), "comma"),
    ([], np.zeros((1, 0)), "at least one"),
])
def test_write_table_refuses_tables_it_could_not_give_back(names, table, match, tmp_path):
    with pytest.raises(ValueError, match=match):
        formats.write_table(names, table, tmp_path / "a", "csv")
    with pytest.raises(ValueError, match="xlsx"):
        formats.write_table(["a"], np.zeros((1, 1)), tmp_path / "a", "xlsx")


# ----------------------------------------------------------------------------- batches


def _batch_from(sc, X0, record):
    """The batch of initial states ``X0`` handed to the kernel as they are: simulate_batch
    refuses a NaN initial state, which fails its vehicle at once here."""
    job = prepare_batch(sc, len(X0), record=record)
    job.X0[:] = X0
    return job.run()


@pytest.fixture(scope="module")
def failing_batch():
    """Four vehicles of tilt-stabilize: 0 and 3 nominal, 1 with a NaN initial position
    (non-finite at once), 2 upside down (flips at the first check)."""
    sc = load_scenario("tilt-stabilize", duration=1.0)
    flip = sc.with_values(**{"initial.attitude_deg": [170.0, 0.0, 0.0]})
    X0 = np.tile(sc.x0, (4, 1))
    X0[1, L.STATE_NAMES.index("x")] = np.nan
    X0[2] = flip.x0
    return sc, flip, X0, _batch_from(sc, X0, "full")


def test_failed_vehicles_are_nan_after_their_last_sample_and_not_ok(failing_batch):
    sc, _, X0, b = failing_batch
    n = len(b.t)
    assert n == sc.n_steps // sc.sample_every + 1
    assert b.statuses() == [Status.OK, Status.NONFINITE, Status.FLIP, Status.OK]
    assert list(b.ok) == [True, False, False, True]
    assert list(b.n_recorded) == [n, 1, 2, n]
    for v in range(4):
        k = int(b.n_recorded[v])
        for rec in (b.x, b.u, b.r, b.aux):
            assert np.isnan(rec[v, k:]).all()
        assert np.isnan(b.times[v, k:]).all() and np.isfinite(b.times[v, :k]).all()
    # the recorded samples are the runs' own: finite but for vehicle 1's NaN start
    for v in (0, 2, 3):
        k = int(b.n_recorded[v])
        for rec in (b.x, b.u, b.r, b.aux):
            assert np.isfinite(rec[v, :k]).all()
    assert np.isnan(b.x[1, 0, L.STATE_NAMES.index("x")])
    # the accessors carry the NaN too, with a leading vehicle axis
    assert b.velocity.shape == (4, n, 3) and np.isnan(b.velocity[2, 2:]).all()
    assert b.euler.shape == (4, n, 3) and np.isnan(b.euler[1, 1:]).all()


def test_a_failed_vehicles_samples_and_times_are_its_run_alone(failing_batch):
    _, flip, _, b = failing_batch
    alone = simulate(flip, progress=False)
    assert alone.status is Status.FLIP
    k = int(b.n_recorded[2])
    assert k == len(alone.t)
    np.testing.assert_array_equal(b.times[2, :k], alone.t)   # the failing step's time last
    np.testing.assert_array_equal(b.x[2, :k], alone.x)
    np.testing.assert_array_equal(b.euler[2, :k], alone.euler)


def test_batch_accessors_are_the_named_columns_with_a_vehicle_axis(failing_batch):
    sc, _, X0, b = failing_batch
    for array, layout_names, groups in GROUPS:
        for accessor, names in groups.items():
            np.testing.assert_array_equal(getattr(b, accessor),
                                          _by_name(getattr(b, array), layout_names, names))
    q = _by_name(b.x[0], L.STATE_NAMES, STATE_GROUPS["quaternion"])
    np.testing.assert_array_equal(b.euler[0], np.array([quat_to_euler(*row) for row in q]))
    assert b.aux_names == AUX_NAMES["lqr"] + L.ALLOC_NAMES
    np.testing.assert_array_equal(b.diagnostic("Fz_cmd"), b.aux[:, :, 2])
    # vehicle 0 is the scenario's own: every accessor equals its single run
    alone = simulate(sc, progress=False)
    for accessor in [*STATE_GROUPS, *COMMAND_GROUPS, *REFERENCE_GROUPS, "euler"]:
        np.testing.assert_array_equal(getattr(b, accessor)[0], getattr(alone, accessor))


def test_final_reference_is_the_last_recorded_reference_also_without_a_recording(
        failing_batch):
    sc, _, X0, b = failing_batch
    last = np.array([b.r[v, k - 1] for v, k in enumerate(b.n_recorded)])
    np.testing.assert_array_equal(b.final_reference, last)
    summary_only = _batch_from(sc, X0, "summary")
    np.testing.assert_array_equal(summary_only.final_reference, b.final_reference)
    np.testing.assert_array_equal(b.references, np.tile(sc.reference_params, (4, 1)))
    pos = _by_name(b.final_state, L.STATE_NAMES, STATE_GROUPS["position"])
    ref = _by_name(last, L.REFERENCE_NAMES, REFERENCE_GROUPS["position_ref"])
    np.testing.assert_array_equal(b.final_position_error,
                                  np.sqrt(np.sum((pos - ref) ** 2, axis=1)))


def test_summary_table_settling_and_overshoot_are_the_metrics_of_the_run_alone():
    sc = load_scenario("tilt-stabilize", duration=4.0)
    b = simulate_batch(sc, 2, record="full")
    m = compute_metrics(simulate(sc, progress=False))
    table = b.summary_table(sc.settle_band)
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        assert m[ax]["settling_time_s"] is not None
        assert table[f"{ax}_settling_time_s"][1] == m[ax]["settling_time_s"]
        assert table[f"{ax}_overshoot_pct"][1] == m[ax]["overshoot_pct"]
    # unsettled in a shorter run: NaN, not 0
    short = simulate_batch(sc.with_values(duration=0.5), 1, record="full").summary_table()
    assert np.isnan(short["x_settling_time_s"][0])


def test_summary_table_without_recordings_has_nan_step_figures(failing_batch):
    sc, _, X0, b = failing_batch
    s = simulate_batch(sc, 3, references=random_targets(sc, 3, np.random.default_rng(1)))
    with pytest.raises(ValueError, match="record"):
        s.velocity
    table = s.summary_table()
    assert list(table["status"]) == [Status.OK] * 3
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        assert np.isnan(table[f"{ax}_settling_time_s"]).all()
        assert np.isnan(table[f"{ax}_overshoot_pct"]).all()
    assert np.isfinite(table["position_rmse"]).all() and (table["position_rmse"] > 0).all()
    full = b.summary_table()
    assert list(full["status"]) == b.statuses()
    np.testing.assert_array_equal(full["steps"], b.steps)
    assert full["steps"][1] == 0 and np.isnan(full["final_position_error"][1])
    # vehicle 1 sampled a NaN position: no position figures, though the kernel's running
    # maximum passed over the NaN
    assert np.isnan(full["position_rmse"][1]) and np.isnan(full["position_error_max"][1])


def test_summary_step_figures_stop_at_the_first_non_finite_sample(failing_batch):
    # a vehicle whose last sample diverged has the figures of its samples before
    sc = load_scenario("tilt-stabilize", duration=4.0)
    b = simulate_batch(sc, 1, record="full")
    cut = dataclasses.replace(b, n_recorded=b.n_recorded - 1)
    nan_last = dataclasses.replace(b, x=b.x.copy())
    nan_last.x[0, -1] = np.nan
    want, got = cut.summary_table(), nan_last.summary_table()
    for ax in ("x", "y", "z", "phi", "theta", "psi"):
        for key in (f"{ax}_settling_time_s", f"{ax}_overshoot_pct"):
            assert np.isfinite(want[key][0])
            assert got[key][0] == want[key][0], key


@pytest.mark.parametrize("control_rate, sample_period", [(1000.0, 0.005), (500.0, 0.003)])
def test_summary_rmse_is_numpys_rmse_of_the_recording_at_the_summary_steps(control_rate,
                                                                           sample_period):
    # the summary takes every s-th step, s the recording period rounded up to a controller
    # update; recording every step, the same samples are picked here by their step number
    sc = load_scenario("tilt-stabilize", [f"control_rate={control_rate}",
                                          f"output.sample_period={sample_period}"],
                       duration=0.6)
    ce, se = sc.control_every, sc.sample_every
    s = math.ceil(se / ce) * ce
    assert s == limits_vector(sc)[LIM_SUMMARY_EVERY]
    R = random_targets(sc, 5, np.random.default_rng(4), position_spread=1.0,
                       attitude_spread=0.3)
    b = simulate_batch(sc, references=R, record="full", sample_every=1)
    assert b.ok.all() and list(b.n_recorded) == [sc.n_steps + 1] * 5
    k = np.arange(sc.n_steps + 1)
    sel = (k % s == 0) & (k % ce == 0) & (k < sc.n_steps)    # summary steps
    pos = _by_name(b.x, L.STATE_NAMES, STATE_GROUPS["position"])[:, sel]
    ref = _by_name(b.r, L.REFERENCE_NAMES, REFERENCE_GROUPS["position_ref"])[:, sel]
    e = np.sqrt(np.sum((pos - ref) ** 2, axis=-1))
    table = b.summary_table()
    np.testing.assert_allclose(table["position_rmse"], np.sqrt(np.mean(e ** 2, axis=1)),
                               rtol=1e-12)
    np.testing.assert_allclose(table["position_error_max"], e.max(axis=1), rtol=1e-12)
    # attitude: the rotation angle between the attitude and the reference, by scipy
    q = _by_name(b.x, L.STATE_NAMES, STATE_GROUPS["quaternion"])[:, sel]
    att = _by_name(b.r, L.REFERENCE_NAMES, REFERENCE_GROUPS["euler_ref"])[:, sel]
    ang = np.empty(e.shape)
    for v in range(5):
        rot = Rotation.from_quat(np.column_stack([q[v, :, 1:], q[v, :, :1]]))
        rot_ref = Rotation.from_euler("ZYX", att[v, :, ::-1])
        ang[v] = (rot_ref.inv() * rot).magnitude()
    np.testing.assert_allclose(table["attitude_rmse"], np.sqrt(np.mean(ang ** 2, axis=1)),
                               rtol=1e-9)


def test_batch_to_pandas_is_the_summary_table_indexed_by_vehicle(failing_batch):
    pd = pytest.importorskip("pandas")
    _, _, _, b = failing_batch
    table = b.summary_table()
    df = b.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "vehicle"
    assert list(df.columns) == [c for c in table if c != "vehicle"]
    assert list(df["status"]) == b.statuses()
    np.testing.assert_array_equal(df["position_rmse"].to_numpy(), table["position_rmse"])


def test_a_hand_made_batch_result_without_the_new_fields_still_summarises():
    b = BatchResult(final_state=np.zeros((2, L.NX)), status=np.array([0, 3]),
                    steps=np.array([5, 2]), summary=np.zeros((2, 8)))
    table = b.summary_table()
    assert np.isnan(table["final_position_error"]).all()
    assert np.isnan(table["position_rmse"]).all()     # no summary samples: NaN, not 0
    assert list(table["status"]) == [Status.OK, Status.FLIP]


def test_run_writes_the_trajectory_in_every_format_asked_and_each_reads_back_the_same(
        tmp_path, capsys):
    from rotorlab import cli
    from rotorlab.analysis.formats import read_table

    out = tmp_path / "o"
    rc = cli.main(["run", "tilt-stabilize", "--duration", "0.2", "--no-plots", "--out",
                   str(out), "--formats", "csv,npz,mat,parquet"])
    assert rc == 0, capsys.readouterr().err
    names, table = read_table(out / "trajectory.csv")
    for fmt in ("npz", "mat", "parquet"):
        n2, t2 = read_table(out / f"trajectory.{fmt}")
        assert len(n2) == len(names)
        np.testing.assert_array_equal(t2, table)
    # a later run into the folder, in other formats, replaces the whole set
    rc = cli.main(["run", "tilt-stabilize", "--duration", "0.1", "--no-plots", "--out",
                   str(out), "--formats", "npz"])
    assert rc == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "scenario.toml",
                                                     "trajectory.npz"]
    rc = cli.main(["run", "tilt-stabilize", "--out", str(tmp_path / "p"), "--formats", "xls"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "xls" in err
    assert not (tmp_path / "p").exists()
