"""The main job: the whole pipeline writes every result and compares with the paper."""

from __future__ import annotations

import json

import matplotlib.image
import numpy as np
import pytest

import pedexo
from pedexo.reproduce import PAPER, reproduce


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    lines: list[str] = []
    return reproduce(8, out, progress=lines.append), lines


def test_every_result_file_is_written(run):
    result, lines = run
    keys = ("urdf", "gait", "simulation", "gait_paper", "sim_paper", "stability", "html")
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
        "peak torque",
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
    """The paper's setting walks only if nobody looks at the contact; pedexo's default walks with
    every check on, and in MuJoCo."""
    result, _ = run
    paper, default = result.paper, result.default
    assert paper.simulation.completed and not paper.checked.completed
    assert paper.simulation.contact_margins()["min_normal_force"] < 0  # the ground pulls
    assert default.checked.completed and default.gait.contact_valid()
    assert default.mujoco is not None and default.mujoco.completed
    row = next(line for line in result.table.splitlines() if line.startswith("contact-valid"))
    assert row.split()[1:3] == ["NO", "yes"]
