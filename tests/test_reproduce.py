"""The main job: the whole pipeline writes every result and compares with the paper."""

from __future__ import annotations

import json

import matplotlib.image
import numpy as np
import pytest

import pedexo
from pedexo.reproduce import PAPER, reproduce
from pedexo.reproduce_modes import DEVICE_MUJOCO_DURATION, mujoco_walk, paper_mode


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    lines: list[str] = []
    return reproduce(8, out, progress=lines.append, parallel=True), lines


def test_every_result_file_is_written(run):
    result, lines = run
    keys = ("urdf", "urdf_point", "gait", "simulation", "gait_paper", "sim_paper", "stability")
    keys += ("html", "normative", "normative_paper", "mujoco_paper")
    for key in (*keys, "mujoco", "summary"):
        assert result.files[key].is_file() and result.files[key].stat().st_size > 0, key
    assert any(line.startswith("[6/6]") for line in lines)
    summary = json.loads(result.files["summary"].read_text())
    assert summary["pedexo_version"] == pedexo.__version__
    assert summary["default"]["gait"]["stats"]["success"]
    manifest = json.loads((result.out / "manifest.json").read_text())
    assert set(manifest["files"]) >= {p.name for p in result.out.iterdir() if p.is_file()} - {
        "manifest.json"
    }


def test_plots_are_real_pictures(run):
    result, _ = run
    plots = [p for k, p in result.files.items() if k.startswith("plot:")]
    assert len(plots) == 6
    for path in plots:
        image = matplotlib.image.imread(path)
        assert image.shape[0] > 200 and image.shape[1] > 400
        assert float(np.var(image[..., :3])) > 1e-3, path  # not a blank canvas


def test_table_has_the_papers_numbers_beside_pedexos(run):
    result, _ = run
    table = result.table
    for words in (
        "Table 2 HAT mass",
        "Table 5 step period",
        "Table 6 Thigh mass",
        "optimized step period",
        "steady-state step period",
        "with every contact check on",
        "contact-valid",
        "MuJoCo walk",
        "RMS error vs phase reference",
        "Poincaré spectral radius",
        "peak moment / normative, stance knee",
        "peak vertical ground force (child body weights)",
        "peak torque",
        "exoskeleton supplies, stance hip: peak (N m)",
        "child supplies, swing knee: peak / normative",
    ):
        assert words in table, words
    assert f"{PAPER['optimized_period']:g}" in table and "21.42" in table


def test_reproduced_tables_agree_with_the_paper(run):
    result, _ = run
    child = pedexo.Child.from_age(8)
    assert child.hat.mass == pytest.approx(PAPER["table2"]["HAT"][1], rel=5e-3)
    gait = result.gait
    low, high = gait.bounds["step_period"]
    assert low <= gait.step_period <= high  # Table 5 ± 2 SD
    assert result.simulation.outcome == "completed"
    assert len(result.simulation.step_periods) >= 8  # 5 s of walking


def test_paper_mode_is_reported_honestly(run):
    """The paper's setting walks only if nobody looks at the contact; pedexo's default, device
    mode (rocker feet, GaitOptions.device(): the child's torques and ground forces), walks
    with every check on, and 20 steps in MuJoCo."""
    result, _ = run
    paper, default = result.paper, result.default
    assert paper.gait.model.foot_radius == 0 and default.gait.model.foot_radius > 0
    assert pedexo.GaitOptions.from_dict(default.gait.options) == pedexo.GaitOptions.device()
    assert paper.simulation.completed and not paper.checked.completed
    assert paper.simulation.contact_margins()["min_normal_force"] < 0  # the ground pulls
    assert default.checked.completed and default.gait.contact_valid()
    assert default.mujoco is not None and default.mujoco.completed
    assert len(default.mujoco.step_periods) >= 20
    comparison = pedexo.compare_to_normative(default.gait)
    joints = ("stance hip", "stance knee", "swing hip", "swing knee")
    assert max(comparison.row("moment", j).peak_ratio for j in joints) <= 1.5
    row = next(line for line in result.table.splitlines() if line.startswith("contact-valid"))
    assert row.split()[1:3] == ["NO", "yes"]
    # the child's ankle, in the MuJoCo walk as MuJoCo measures it (the summary's figures)
    mujoco = result.summary["default"]["figures"]["mujoco"]
    assert mujoco["ankle_peak"] == pytest.approx(default.mujoco.stance_ankle_moment.max())


def test_paper_mode_from_the_worker_process_is_this_process_result(run):
    """``reproduce`` computes paper mode (and the default's plots) in a spawned process while
    it computes the default: the worker's gait, walks, Poincaré analysis and MuJoCo walk are
    this process's, bit for bit, and the progress lines come in order."""
    result, lines = run
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child, snap_to_hole=False)
    model = pedexo.BipedModel.from_urdf(pedexo.build_urdf(child, fit))
    here, _ = paper_mode(model, child, fit, True, True)
    there = result.paper
    for name in ("t", "q", "dq", "u", "stance_force"):
        assert np.array_equal(getattr(here.gait, name), getattr(there.gait, name)), name
    for walk in ("simulation", "checked", "mujoco"):
        a, b = getattr(here, walk), getattr(there, walk)
        assert a.outcome == b.outcome, walk
        for name in ("t", "q", "dq", "u"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (walk, name)
    assert np.array_equal(here.stability.eigenvalues, there.stability.eigenvalues)
    default = result.default
    rocker = pedexo.BipedModel.from_urdf(pedexo.build_urdf(child, fit, foot="rocker"))
    law = pedexo.FeedforwardPD(default.gait)
    walk, _ = mujoco_walk(rocker, default.gait, law, DEVICE_MUJOCO_DURATION)
    for name in ("t", "q", "dq", "u", "stance_force"):
        assert np.array_equal(getattr(walk, name), getattr(default.mujoco, name)), name
    order = [
        next(i for i, line in enumerate(lines) if line.startswith(f"[{k}/6]")) for k in (2, 3, 4)
    ]
    assert order == sorted(order)


def test_point_feet_is_a_third_column(tmp_path):
    """``reproduce(point_feet=True)``: the contact-valid gait on the paper's point feet beside
    the two modes, its files written, and its figures those of its own gait file."""
    lines: list[str] = []
    result = reproduce(
        8,
        tmp_path / "out",
        progress=lines.append,
        html=False,
        plots=False,
        stability=False,
        mujoco=False,
        point_feet=True,
    )
    table = result.table.splitlines()
    header = next(line for line in table if line.startswith("quantity"))
    assert header.split("  ")[0] == "quantity" and "pedexo point feet" in header
    point = pedexo.Gait.load(result.files["gait_point"])
    assert point.model.foot_radius == 0
    assert point.options["max_moment_ratio"] is None  # the default GaitOptions
    assert result.default.gait.model.foot_radius > 0
    figures = result.summary["point_feet"]["figures"]
    comparison = pedexo.compare_to_normative(point)
    row = next(line for line in table if "normative, stance knee" in line)
    assert f"{comparison.row('moment', 'stance knee').peak_ratio:.4g}" in row
    assert figures["contact_valid"] and figures["checked_outcome"] == "completed"
    assert figures["spectral_radius"] is None  # stability=False
    assert (tmp_path / "out" / "normative8_point.csv").is_file()
    # the actuator note names the modes over the rating when the modes disagree
    knee = next(line for line in table if "peak torque, stance knee" in line)
    device = result.default.gait
    assert device.peak_torques()[1] <= 21.1 < point.peak_torques()[1]
    assert knee.endswith("peak 21.1: paper mode, point feet")
    # the bound note names the modes each part is true of: the device's step is inside the
    # length band, paper mode's and the point feet's at its lower bound
    steps = next(line for line in table if "optimized step length" in line)
    assert device.bounds["step_length"][0] < device.step_length
    assert "speed at its lower bound (default)" in steps
    assert (
        "step length at its lower bound, speed at its lower bound (paper mode, point feet)" in steps
    )
