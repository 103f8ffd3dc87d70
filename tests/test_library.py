"""The gait library: the same results on every engine (serial, local processes, Dask), the
index read by pandas, failed cases as rows, the cache and resuming, the folder's rules.

One small library (ages 6-9 × "Free": two chunks of two cases, each a cold and a warm solve;
≈ 0.5 s per case) runs once per engine (module fixtures); the failure cases solve at most one
short problem each. The warm starts give the cold starts' gaits (to the solver's tolerance), and
a resumed chunk starts its cases from the same neighbours (the same gaits, bit for bit).
"""

from __future__ import annotations

import contextlib
import fcntl
import io
import json
import logging
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pedexo
import pedexo.library as library_module
from pedexo.conventions import ACTUATED, ACTUATED_LABELS
from pedexo.errors import InvalidInputError, OutOfRangeError, PedexoError
from pedexo.gait import Gait
from pedexo.library import Library, LibraryOptions, library
from pedexo.library_chunks import CHUNK_SIZE, features, plan_chunks, run_chunk, work
from pedexo.library_index import CHILD_COLUMNS, COLUMNS, plan_cases, run_case

SMALL = {"ages": (6, 7, 8, 9), "speeds": ("Free",), "quiet": True}
NAMES = [f"age{a}_free_device" for a in (6, 7, 8, 9)]
TIMES = {"wall_time", "optimize_time", "stability_time"}
ARRAYS = ("t", "q", "dq", "ddq", "u", "stance_force", "reference", "impulse")


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> Library:
    return library(tmp_path_factory.mktemp("lib") / "serial", workers=1, **SMALL)


@pytest.fixture(scope="module")
def pool(tmp_path_factory) -> Library:
    return library(tmp_path_factory.mktemp("lib") / "pool", workers=2, **SMALL)


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    ) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def dask(tmp_path_factory, cluster) -> Library:
    out = tmp_path_factory.mktemp("lib") / "dask"
    return library(out, scheduler=cluster.scheduler_address, **SMALL)


@pytest.fixture(scope="module")
def children(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("children") / "children.csv"
    path.write_text(
        "id,height,mass,age,hip_width_setting\n"
        "solvable,1.30,29.5,7.5,\n"  # a good child: fails by the option set's max_iter only
        "word,tall,29.5,,\n"  # not a number
        "heavy,1.30,200,,\n"  # outside the measured limits
        "wide,1.30,29.5,,0.30\n"  # a frame setting outside Table 3
        ",,,,\n",  # an empty line
        encoding="utf-8",
    )
    return path


FAILING = {"speeds": ("Free",), "option_sets": ({"name": "short", "max_iter": 1},), "quiet": True}


@pytest.fixture(scope="module")
def failures(tmp_path_factory, children) -> Library:
    return library(tmp_path_factory.mktemp("lib") / "failures", children=children, **FAILING)


def _comparable(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in TIMES}


def _arrays(lib: Library, case: str) -> dict[str, np.ndarray]:
    data = json.loads((lib.folder / lib.row(case)["gait_file"]).read_text())
    return {k: np.asarray(data[k]) for k in ARRAYS}


# -- one result whatever the engine ---------------------------------------------------------------
@pytest.mark.parametrize("engine", ["pool", "dask"])
def test_every_engine_gives_the_serial_results(serial, engine, request):
    other = request.getfixturevalue(engine)
    assert serial.engine == "serial"
    assert other.engine.startswith("2 local processes" if engine == "pool" else "Dask tcp://")
    assert [r["case"] for r in other.rows] == NAMES
    assert other.counts == serial.counts == {"ok": 4}
    for mine, theirs in zip(serial.rows, other.rows):
        a, b = _comparable(mine), _comparable(theirs)
        assert a.keys() == b.keys()
        for key in a:
            if isinstance(a[key], float):
                assert b[key] == pytest.approx(a[key], rel=1e-7, abs=1e-9), key
            else:
                assert b[key] == a[key], key
        ours, yours = _arrays(serial, mine["case"]), _arrays(other, mine["case"])
        for name in ARRAYS:
            np.testing.assert_allclose(yours[name], ours[name], rtol=1e-7, atol=1e-9)


def test_the_index_is_read_by_pandas(serial):
    frame = pd.read_csv(serial.folder / "index.csv")
    assert list(frame.columns) == [name for name, _, _ in COLUMNS]
    assert len(frame) == 4 and set(frame["status"]) == {"ok"}
    for name, kind, _ in COLUMNS:
        if kind == "float" and frame[name].notna().all():
            assert frame[name].dtype == np.float64, name
    assert frame["within_peak_rating"].dtype == bool
    row = frame.iloc[2]
    assert row["age"] == 8 and row["speed_group"] == "Free" and row["iterations"] > 0
    assert row["step_period_low"] < row["step_period"] < row["step_period_high"]
    # device mode's 8-year-old: the step length inside Table 5's band, the speed on -2 SD
    assert row["step_length_on_bound"] == "no" and row["speed_on_bound"] == "lower"
    assert row["speed"] == pytest.approx(row["speed_low"], rel=1e-6)
    assert row["actuator_peak_torque"] == 21.1 and row["actuator_continuous_torque"] == 5.9
    assert row["peak_torque_hip"] == max(
        row["peak_torque_stance_hip"], row["peak_torque_swing_hip"]
    )
    assert row["peak_torque_hip_ratio"] == pytest.approx(row["peak_torque_hip"] / 21.1)
    assert row["contact_min_normal_force_bw"] >= 0.2 - 1e-6 and row["contact_valid"]
    assert np.isnan(row["spectral_radius"])  # stability=False
    assert row["pedexo_version"] == pedexo.__version__ and len(row["key"]) == 64
    assert serial.to_dataframe().shape == frame.shape


def test_the_gait_files_are_gait_save_files(serial, tmp_path):
    path = serial.folder / serial.row("age8_free_device")["gait_file"]
    gait = serial.gait("age8_free_device")
    assert gait.child["age"] == 8 and gait.options["speed"] == "Free"
    assert gait.save(tmp_path / "again.json").read_bytes() == path.read_bytes()
    assert gait.step_period == serial.row("age8_free_device")["step_period"]
    # the issue 11 targets per case: the moments and the vertical force against Schwartz's
    row, normative = serial.row("age8_free_device"), pedexo.compare_to_normative(gait)
    peaks = np.abs(gait.u).max(axis=0) / np.array(
        [normative.row("moment", name).normative_peak for name in ACTUATED_LABELS]
    )
    assert [row[f"moment_ratio_{j}"] for j in ACTUATED] == pytest.approx(peaks, rel=1e-12)
    assert 0.8 < row["moment_ratio_stance_ankle"] < 1.5
    weight = gait.child["mass"] * gait.model.g
    assert row["vertical_force_child_bw"] == pytest.approx(gait.stance_force[:, 1].max() / weight)


def test_the_library_loads_and_draws_its_figure(serial):
    loaded = Library.load(serial.folder)
    assert loaded.rows == serial.rows and loaded.complete
    meta = json.loads((serial.folder / "library.json").read_text())
    assert meta["format"] == "pedexo-library" and meta["counts"] == {"ok": 4}
    assert meta["options"]["ages"] == [6.0, 7.0, 8.0, 9.0]
    assert (serial.folder / "library.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in (serial.folder / "gaits").iterdir()) == [
        f"{name}.json" for name in NAMES
    ]


def test_a_dask_client_given_stays_open(failures, cluster, children, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.Client(cluster, set_as_default=False) as client:
        lib = library(tmp_path / "lib", children=children, client=client, figure=False, **FAILING)
        assert client.status == "running"
    assert lib.engine.startswith("Dask")
    assert [_comparable(r) for r in lib.rows] == [_comparable(r) for r in failures.rows]


def test_a_case_with_stability_has_its_spectral_radius(serial):
    point = ({"name": "point", "mode": "point"},)  # point feet: the exact sensitivities
    case = plan_cases(ages=(8,), speeds=("Free",), option_sets=point, stability=True)[0]
    assert case["stability"] == {"rtol": 1e-8, "atol": 1e-10, "delta": 1e-4}
    case["stability"] = {"rtol": 1e-6, "atol": 1e-8, "delta": 1e-3}  # looser: 3 s, not 8 s
    row = run_case(case)["row"]
    assert row["status"] == "ok" and row["stable"] and row["stability_reason"] is None
    assert row["spectral_radius"] == pytest.approx(0.872, abs=0.01)  # README: 0.87
    assert row["stability_step_period"] == pytest.approx(row["step_period"], abs=2e-3)
    assert 0 < row["stability_time"] < row["wall_time"]


def test_a_case_walks_in_mujoco_when_asked():
    """With ``mujoco``, a solved case's gait walks in MuJoCo (the independent simulator) on its
    URDF: the 6-year-old's free step walks there at the rigid period (within 3 %); its Very Fast
    step solves and is contact-valid on the rigid model, but in MuJoCo its feet leave the
    ground after its first step (it runs), which the row says."""
    free, fast = plan_cases(ages=(6,), speeds=("Free", "Very Fast"), mujoco=3.0)
    assert free["mujoco"] == {"duration": 3.0, "ground_friction": 0.6}
    walked = run_case(free)["row"]
    assert walked["status"] == "ok" and walked["mujoco_outcome"] == "completed"
    assert walked["mujoco_reason"] is None and walked["mujoco_steps"] >= 5
    assert walked["mujoco_step_period"] == pytest.approx(walked["step_period"], rel=0.03)
    assert abs(walked["mujoco_period_change"]) < 0.03
    assert 0 < walked["mujoco_time"] < walked["wall_time"]
    runs = run_case(fast)["row"]
    assert runs["status"] == "ok" and runs["contact_valid"]
    assert runs["mujoco_outcome"] == "stance_liftoff" and runs["mujoco_steps"] <= 2
    assert "no foot on the ground" in runs["mujoco_reason"]
    assert run_case(plan_cases(ages=(6,), speeds=("Free",))[0])["row"]["mujoco_outcome"] is None


# -- warm starts ---------------------------------------------------------------------------------
def test_a_warm_started_case_gives_its_cold_gait(serial):
    """Each chunk's first case is solved cold, the next from it; the warm start converges to
    the cold start's gait (IPOPT's tol 1e-8 on the scaled KKT error: angles to ~1e-7 rad,
    torques to ~1e-5 N m) in fewer iterations."""
    starts = {r["case"]: r["warm_start_from"] for r in serial.rows}
    assert starts == {
        "age6_free_device": None,
        "age7_free_device": "age6_free_device",
        "age8_free_device": None,
        "age9_free_device": "age8_free_device",
    }
    case = plan_cases(ages=(9,), speeds=("Free",))[0]
    cold = run_case(case)
    assert cold["row"]["warm_start_from"] is None
    warm = serial.row("age9_free_device")
    assert warm["iterations"] < cold["row"]["iterations"]
    assert warm["objective"] == pytest.approx(cold["row"]["objective"], rel=1e-8)
    assert warm["step_period"] == pytest.approx(cold["row"]["step_period"], abs=1e-8)
    ours = _arrays(serial, "age9_free_device")
    theirs = {k: np.asarray(v) for k, v in json.loads(cold["gait"]).items() if k in ARRAYS}
    for name, atol in (("t", 1e-8), ("q", 1e-6), ("dq", 1e-4), ("u", 1e-3)):
        np.testing.assert_allclose(ours[name], theirs[name], atol=atol, rtol=1e-5, err_msg=name)


def test_a_resumed_chunk_starts_from_the_same_neighbour(serial, tmp_path):
    """A warm-started case computed again (its gait file changed) starts from its cached
    neighbour's gait file: the gait of the uninterrupted run, bit for bit."""
    out = shutil.copytree(serial.folder, tmp_path / "copy")
    (out / "gaits" / "age9_free_device.json").write_text("{}")
    again = library(out, workers=1, figure=False, **SMALL)
    assert again.computed == 1 and again.reused == 3
    assert _comparable(again.row("age9_free_device")) == _comparable(serial.rows[3])
    ours, theirs = _arrays(serial, "age9_free_device"), _arrays(again, "age9_free_device")
    for name in ARRAYS:
        np.testing.assert_array_equal(theirs[name], ours[name], name)


def test_the_chunks_follow_the_cases_alone(children):
    """The 30 census cases: 10 chunks of 3, each of one speed group and of children next in
    size, the fastest group's first; the same chunks whatever order the cases come in. A
    measured child without a height comes last in its group."""
    cases = plan_cases()
    chunks = plan_chunks(cases)
    assert len(chunks) == 10 and {len(c) for c in chunks} == {CHUNK_SIZE}
    groups = [cases[c[0]]["speed"] for c in chunks]
    assert groups == [s for s in reversed(pedexo.SPEEDS) for _ in range(2)]
    for chunk in chunks:
        assert len({cases[i]["speed"] for i in chunk}) == 1
        heights = [features(cases[i])["height"] for i in chunk]
        assert heights == sorted(heights)
        ages = [cases[i]["child"]["age"] for i in chunk]
        assert ages in ([6, 7, 8], [9, 10, 11])
    names = sorted(tuple(cases[i]["name"] for i in c) for c in chunks)
    shuffled = [cases[i] for i in np.random.default_rng(0).permutation(len(cases))]
    assert sorted(tuple(shuffled[i]["name"] for i in c) for c in plan_chunks(shuffled)) == names
    mixed = plan_cases(ages=(6, 11), children=children, speeds=("Free",))
    (chunk_a, chunk_b) = plan_chunks(mixed)  # 6 cases: two chunks of three
    order = [mixed[i]["child_id"] for i in chunk_a + chunk_b]
    # by height (1.18, 1.30 m ..., 1.45 m), then mass (29.5, 200 kg), then age (7.5, none)
    assert order == ["age6", "solvable", "wide", "heavy", "age11", "word"]


def test_work_items_hold_the_cached_neighbours(serial):
    cases = plan_cases(ages=(6, 7, 8, 9), speeds=("Free",))
    texts = {n: serial.folder.joinpath("gaits", f"{n}.json").read_text() for n in NAMES}
    items = work(cases, {"age7_free_device"}, texts.get)
    assert len(items) == 1 and items[0]["run"] == [False, True]
    assert [c["name"] for c in items[0]["cases"]] == NAMES[:2]
    assert items[0]["gaits"] == {"age6_free_device": texts["age6_free_device"]}
    assert work(cases, set(), texts.get) == []
    items = work(cases, {"age6_free_device", "age9_free_device"}, texts.get)
    assert [i["run"] for i in items] == [[True, False], [False, True]]
    assert items[0]["gaits"] == {} and list(items[1]["gaits"]) == ["age8_free_device"]


def test_a_case_after_an_unsolved_one_starts_cold(children):
    """No solved neighbour (the chunk's first case is invalid): the next case starts cold."""
    bad, good = plan_cases(children=children, speeds=("Free",))[1:2] + plan_cases(
        ages=(6,), speeds=("Free",)
    )
    results = run_chunk({"cases": [bad, good], "run": [True, True], "gaits": {}})
    assert [r["row"]["status"] for r in results] == ["invalid", "ok"]
    assert results[1]["row"]["warm_start_from"] is None


# -- failures are rows ---------------------------------------------------------------------------
def test_failed_cases_are_rows_with_their_reason(failures):
    status = {r["child"]: r["status"] for r in failures.rows}
    assert status == {
        "solvable": "failed",
        "word": "invalid",
        "heavy": "invalid",
        "wide": "invalid",
    }
    solvable = failures.row("solvable_free_short")
    assert "Maximum_Iterations_Exceeded" in solvable["reason"]
    assert solvable["solver_status"] == "Maximum_Iterations_Exceeded"
    assert solvable["leg_length"] > 0 and solvable["speed_low"] > 0  # the bounds are still there
    assert solvable["gait_file"] is None
    assert "height" in failures.row("word_free_short")["reason"]
    assert "mass" in failures.row("heavy_free_short")["reason"]
    assert "hip width" in failures.row("wide_free_short")["reason"]
    assert failures.row("wide_free_short")["hip_width_setting"] == 0.30
    assert list((failures.folder / "gaits").iterdir()) == []
    frame = pd.read_csv(failures.folder / "index.csv")
    assert frame["height"].dtype == np.float64 and np.isnan(frame["height"][1])
    assert (failures.folder / "library.png").is_file()  # nothing to draw, still a figure


def test_a_failing_engine_makes_error_rows_that_a_resume_runs_again(tmp_path, children):
    class GoneCluster:
        scheduler = None

        def map(self, *args, **kwargs):
            raise OSError("the cluster went away")

    out = tmp_path / "lib"
    lib = library(out, children=children, client=GoneCluster(), figure=False, **FAILING)
    assert lib.counts == {"error": 4} and lib.computed == 4
    assert all("the cluster went away" in r["reason"] for r in lib.rows)
    again = library(out, children=children, workers=1, figure=False, **FAILING)
    assert again.computed == 4 and again.counts == {"failed": 1, "invalid": 3}


def test_an_interrupted_library_is_resumable(tmp_path, children):
    class Interrupt:
        scheduler = None

        def map(self, *args, **kwargs):
            raise KeyboardInterrupt

    out = tmp_path / "lib"
    with pytest.raises(KeyboardInterrupt):
        library(out, children=children, client=Interrupt(), figure=False, **FAILING)
    partial = Library.load(out)
    assert not partial.complete and partial.counts == {"pending": 4}
    assert not (out / ".lock").exists()  # an interrupted library keeps no lock
    assert len(pd.read_csv(out / "index.csv")) == 4
    done = library(out, children=children, workers=1, figure=False, **FAILING)
    assert done.complete and done.computed == 4


# -- the cache -----------------------------------------------------------------------------------
def test_a_second_run_reuses_every_case(serial):
    gaits = {p: p.stat().st_mtime_ns for p in (serial.folder / "gaits").iterdir()}
    again = library(serial.folder, workers=1, **SMALL)
    assert again.computed == 0 and again.reused == 4 and again.engine == ""
    assert again.rows == serial.rows
    assert {p: p.stat().st_mtime_ns for p in gaits} == gaits
    assert again.wall_time < 10.0  # no optimization: the hashes, the index and the figure


def test_a_changed_gait_file_is_computed_again(serial, tmp_path):
    out = shutil.copytree(serial.folder, tmp_path / "copy")
    (out / "gaits" / "age6_free_device.json").write_text("{}")
    again = library(out, workers=1, figure=False, **SMALL)
    assert again.computed == 1 and again.reused == 3
    assert _comparable(again.row("age6_free_device")) == _comparable(serial.rows[0])


def test_failures_are_reused_unless_retried_and_new_children_are_added(failures, children):
    again = library(failures.folder, children=children, figure=False, **FAILING)
    assert again.computed == 0 and again.rows == failures.rows
    more = children.read_text() + "late,1.31,,\n"  # a child without a mass
    bigger = children.with_name("more.csv")
    bigger.write_text(more)
    grown = library(failures.folder, children=bigger, figure=False, **FAILING)
    assert grown.computed == 1 and grown.row("late_free_short")["status"] == "invalid"
    retried = library(failures.folder, children=bigger, retry_failed=True, figure=False, **FAILING)
    assert retried.computed == 5 and retried.counts == {"failed": 1, "invalid": 4}


def test_the_key_follows_the_inputs():
    def key(**options):
        return plan_cases(ages=(8,), speeds=("Free",), **options)[0]["key"]

    same = {"option_sets": ({"name": "other", "nodes": 16},)}  # the default value: same inputs
    assert key() == key(**same)
    assert plan_cases(ages=(8,), speeds=("free",))[0]["key"] == key()
    point = {"name": "point", "mode": "point"}
    changed = [
        key(option_sets=({"name": "default", "nodes": 20},)),
        key(stability=True),
        key(mujoco=5.0),
        key(mujoco=10.0),
        key(snap_to_hole=False),
        key(option_sets=({"name": "default", "foot": "point"},)),
        key(option_sets=(point,)),
        key(option_sets=({"name": "paper", "mode": "paper"},)),
        plan_cases(ages=(8.5,), speeds=("Free",))[0]["key"],
        plan_cases(ages=(8,), speeds=("Fast",))[0]["key"],
    ]
    assert len({key(), *changed}) == 11
    assert key(mujoco=None) == key()  # no walk adds nothing: older keys stand
    # the mode's own foot, named or not, is the same input; point feet add nothing to the
    # inputs, so that the keys of libraries made before device mode was the default stand
    assert key(option_sets=({"name": "d", "mode": "device", "foot": "rocker"},)) == key()
    assert key(option_sets=({**point, "foot": "point"},)) == key(option_sets=(point,))
    assert "foot" not in plan_cases(ages=(8,), speeds=("Free",), option_sets=(point,))[0]["options"]
    assert key(option_sets=(library_module.device_option_set(),)) == key()


def test_a_device_option_set_solves_on_rocker_feet(tmp_path):
    """``device_option_set()`` (the default of ``pedexo library``): rocker feet and the device
    options; the second case starts from the first, and both are the optimizer's gaits."""
    result = library(
        tmp_path / "lib",
        ages=(8, 9),
        speeds=("Free",),
        option_sets=(library_module.device_option_set(),),
        workers=1,
        quiet=True,
        figure=False,
    )
    first, second = result.row("age8_free_device"), result.row("age9_free_device")
    assert (first["status"], second["status"]) == ("ok", "ok")
    assert first["warm_start_from"] is None and second["warm_start_from"] == "age8_free_device"
    gait = result.gait("age8_free_device")
    assert gait.model.foot_radius > 0
    assert gait.options["torque_weights"] == pytest.approx(pedexo.normative_torque_weights())
    child = pedexo.Child.from_age(8)
    model = pedexo.BipedModel.from_child(child, foot="rocker")
    direct = pedexo.optimize_gait(model, child, options=pedexo.GaitOptions.device())
    assert gait.step_period == pytest.approx(direct.step_period, abs=1e-6)
    np.testing.assert_allclose(gait.q, direct.q, atol=1e-6)


def test_the_plan_crosses_children_speeds_and_option_sets(children):
    sets = ({"name": "a"}, {"name": "b", "torque_limit": 21.1})
    cases = plan_cases(ages=(6,), children=children, speeds=("Slow", "Very Fast"), option_sets=sets)
    assert len(cases) == 5 * 2 * 2
    assert [c["name"] for c in cases[:4]] == [
        "age6_slow_a",
        "age6_slow_b",
        "age6_very-fast_a",
        "age6_very-fast_b",
    ]
    assert cases[5]["child"] == {
        "height": 1.3,
        "mass": 29.5,
        "age": 7.5,
        "thigh_length": None,
        "shank_length": None,
        "hip_width": None,
    }
    assert len(plan_cases()) == 6 * 5  # the default: ages 6-11, every speed group
    given = plan_cases(children=[{"height": "1.3", "mass": 29.5, "age": np.float64(7.5)}])[0]
    assert given["child"] == cases[5]["child"] and given["name"] == "row1_very-slow_device"
    whole = plan_cases(children=[{"height": 1.3, "mass": 30}])[0]["child"]["mass"]
    assert isinstance(whole, float) and whole == 30  # 30 and 30.0: the same key
    same = plan_cases(children=children, speeds=("Very Slow",), option_sets=({"name": "z"},))
    assert same[0]["child_id"] == "solvable" and same[0]["key"] == given["key"]  # names aside


# -- the folder and the options ------------------------------------------------------------------
def test_a_folder_of_other_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(PedexoError, match="holds other files"):
        library(tmp_path, **SMALL)
    (tmp_path / "manifest.json").write_text('{"format": "pedexo-results"}')  # not a library
    with pytest.raises(PedexoError, match="holds other files"):
        library(tmp_path, **SMALL)
    with pytest.raises(PedexoError, match="not a directory"):
        library(tmp_path / "notes.txt", **SMALL)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["manifest.json", "notes.txt"]


def test_a_library_in_use_is_refused(serial):
    with open(serial.folder / ".lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(PedexoError, match="in use"):
            library(serial.folder, workers=1, **SMALL)


@pytest.mark.parametrize(
    ("options", "error"),
    [
        ({"ages": (5,)}, OutOfRangeError),
        ({"ages": "8"}, InvalidInputError),
        ({"speeds": ("Jogging",)}, InvalidInputError),
        ({"speeds": ("Free", "free")}, InvalidInputError),
        ({"option_sets": ({"name": "a b"},)}, InvalidInputError),
        ({"option_sets": ({"name": "a"}, {"name": "a"})}, InvalidInputError),
        ({"option_sets": ({"name": "a", "nodez": 3},)}, InvalidInputError),
        ({"option_sets": ({"name": "a", "nodes": 2},)}, OutOfRangeError),
        ({"option_sets": ({"name": "a", "foot": "flat"},)}, InvalidInputError),
        ({"workers": 0}, InvalidInputError),
        ({"mujoco": 0.0}, OutOfRangeError),
        ({"mujoco": "5 s"}, InvalidInputError),
        ({"worker": 2}, InvalidInputError),
        ({"children": ({"height": 1.3, "mass": 29, "weight": 29},)}, InvalidInputError),
        ({"children": ({"height": 1.3},)}, InvalidInputError),
        ({"children": ({"id": "x", "height": 1.3, "mass": 29},) * 2}, InvalidInputError),
        ({"children": "/nonexistent/children.csv"}, PedexoError),
    ],
)
def test_bad_options_fail_before_any_file(tmp_path, options, error):
    with pytest.raises(error):
        library(tmp_path / "lib", **{"quiet": True, **options})
    assert not (tmp_path / "lib").exists()


def test_the_progress_bar_goes_to_stderr(tmp_path, capsys):
    rows = ({"id": "x", "height": "tall", "mass": 29.5},)
    library(tmp_path / "lib", children=rows, speeds=("Free",), workers=1, figure=False)
    err = capsys.readouterr().err
    assert "1 cases to run on serial" in err and "1/1" in err
    library(
        tmp_path / "quiet", children=rows, speeds=("Free",), workers=1, figure=False, quiet=True
    )
    assert capsys.readouterr().err == ""


def test_options_dataclass_module_verb_and_columns():
    options = LibraryOptions(ages=(6,), speeds=("very_slow",)).validated()
    assert options.speeds == ("Very Slow",) and options.ages == (6.0,)
    assert callable(library_module) and library_module.library is library
    assert set(CHILD_COLUMNS) >= {"height", "mass", "hip_width_setting", "thigh_length_setting"}
    names = [name for name, _, _ in COLUMNS]
    assert len(names) == len(set(names))
    assert Gait.__name__ == "Gait"


def _has_library_command() -> bool:
    from pedexo.cli import build_parser

    try:
        with contextlib.redirect_stderr(io.StringIO()):
            build_parser().parse_args(["library", "x"])
    except SystemExit:
        return False
    return True


@pytest.mark.skipif(not _has_library_command(), reason="'pedexo library' is not wired yet")
def test_the_command_line(tmp_path, capsys):
    from pedexo.cli import build_parser, main
    from pedexo.cli_library import _option_sets

    (tmp_path / "kids.csv").write_text("id,height,mass\nbad,tall,29\n")
    (tmp_path / "sets.toml").write_text(
        '[[option_sets]]\nname = "a"\n\n[[option_sets]]\nname = "b"\n'
    )
    argv = ["library", str(tmp_path / "lib"), "--children", str(tmp_path / "kids.csv")]
    argv += ["--speeds", "Free", "Very Slow", "--option-sets", str(tmp_path / "sets.toml")]
    assert main([*argv, "--no-figure", "-q", "--json"]) == 2  # a bad child is bad input
    err = capsys.readouterr().err.strip()
    expected = f"{tmp_path / 'kids.csv'}: child bad: height = 'tall' is invalid: expected a number"
    assert err == f"pedexo library: error: {expected}", err
    assert not (tmp_path / "lib").exists()
    (tmp_path / "kids.csv").write_text("id,height,mass\nheavy,1.3,-5\n")
    assert main([*argv, "-q"]) == 2 and "mass = -5 kg" in capsys.readouterr().err
    assert main(["library", str(tmp_path / "lib2"), "--speeds", "Jog", "-q"]) == 2
    capsys.readouterr()
    assert main(["library", str(tmp_path / "lib2"), "--mujoco", "0", "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "pedexo library: error: mujoco = 0 s is outside the allowed range (0, 600] s"
    argv = ["library", str(tmp_path / "all"), "--ages", "8", "--max-iter", "1", "--workers", "1"]
    assert main([*argv, "--speeds", "all", "--no-figure", "-q", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["options"]["speeds"] == list(pedexo.SPEEDS)
    assert not (tmp_path / "lib2").exists() and not (tmp_path / "lib").exists()
    assert not (tmp_path / "all" / ".lock").exists()  # a finished library keeps no lock
    # --mode: the mode of the sets that name none, and of the one set without --option-sets
    parser = build_parser()
    (tmp_path / "modes.toml").write_text(
        '[[option_sets]]\nname = "a"\n\n[[option_sets]]\nname = "b"\nmode = "paper"\n'
    )
    sets = ["library", "x", "--option-sets", str(tmp_path / "modes.toml"), "--nodes", "20"]
    args = parser.parse_args([*sets, "--mode", "point"])
    assert [(s["mode"], s["nodes"]) for s in _option_sets(args)] == [("point", 20), ("paper", 20)]
    (default,) = _option_sets(parser.parse_args(["library", "x"]))
    assert (default["name"], default["mode"]) == ("device", "device")


def test_an_unreachable_scheduler_is_one_line_before_any_file(tmp_path, capsys, monkeypatch):
    from pedexo import library_engines
    from pedexo.cli import main

    monkeypatch.setattr(library_engines, "CONNECT_TIMEOUT", 0.5)
    for address in ("127.0.0.1:1", "not an address"):
        args = ["library", str(tmp_path / "lib"), "--ages", "8", "--speeds", "Free"]
        assert main([*args, "--scheduler", address]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "cannot connect to the Dask scheduler" in err[0], err
        assert repr(address) in err[0] and not (tmp_path / "lib").exists()
