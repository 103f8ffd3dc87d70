"""The command line: outputs, one-line errors, exit codes, no partial files."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pedexo.cli import main

from .conftest import planar_model


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("pedexo")
    return subprocess.run([str(exe), *args], capture_output=True, text=True, cwd=cwd)


def test_urdf_to_file(tmp_path):
    out = tmp_path / "child8.urdf"
    assert main(["urdf", "--age", "8", "-o", str(out)]) == 0
    model = planar_model(out.read_text())
    assert model.nq == 7
    assert [p.name for p in tmp_path.iterdir()] == ["child8.urdf"]  # no temporary left


def test_urdf_measured_and_explicit_settings(tmp_path, capsys):
    out = tmp_path / "m.urdf"
    args = [
        "urdf",
        "--height",
        "1.35",
        "--mass",
        "30",
        "--hip-width",
        "0.25",
        "--thigh-length",
        "0.338",
        "--no-exo",
        "-o",
        str(out),
    ]
    assert main(args) == 0
    text = out.read_text()
    assert "exo_" not in text and 'xyz="0 0.125 0"' in text


def test_params_prints_the_three_tables(capsys):
    assert main(["params", "--age", "8"]) == 0
    text = capsys.readouterr().out
    for word in (
        "Child segments",
        "Exoskeleton components",
        "Child + exoskeleton links",
        "hole 5",
        "22.2",
        "4.404",
        "21.42",
    ):
        assert word in text


def test_help_states_si_units():
    result = run("urdf", "--help")
    assert result.returncode == 0
    assert "[m]" in result.stdout and "[kg]" in result.stdout and "[yr]" in result.stdout


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--age", "3"], ["age = 3", "[6, 11]"]),
        (["--height", "1.3", "--mass", "-5"], ["mass = -5", "[12, 90] kg"]),
        (["--hip-width", "0.30"], ["hip width = 0.3 m", "[0.207, 0.27] m"]),
        (["--age", "eight"], ["--age", "'eight'"]),
        (["--height", "1.3"], ["--mass"]),
    ],
)
def test_bad_input_one_line_no_traceback_no_file(tmp_path, args, words):
    out = tmp_path / "x.urdf"
    result = run("urdf", *args, "-o", str(out))
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_unwritable_output_path(tmp_path):
    result = run("urdf", "--age", "8", "-o", str(tmp_path / "missing" / "x.urdf"))
    assert result.returncode != 0
    assert len(result.stderr.strip().splitlines()) == 1
    assert "cannot write" in result.stderr and "Traceback" not in result.stderr


def test_optimize_writes_a_gait_and_prints_results(tmp_path):
    out = tmp_path / "gait8.json"
    table, figure = tmp_path / "normative8.csv", tmp_path / "normative8.png"
    result = run(
        "optimize",
        "--age",
        "8",
        "-o",
        str(out),
        "--normative-out",
        str(table),
        "--normative-plot",
        str(figure),
    )
    assert result.returncode == 0, result.stderr
    rows = list(csv.DictReader(table.open(encoding="utf-8")))
    assert len(rows) == 12 and rows[0]["name"] == "stance hip" and float(rows[0]["mass"]) == 31.6
    assert [r["name"] for r in rows if r["quantity"] == "moment"][-1] == "stance ankle"
    assert figure.read_bytes()[:4] == b"\x89PNG"
    assert "step period (s)" in result.stdout and "0.518" in result.stdout
    assert "objective" in result.stderr and "infeasibility" in result.stderr  # live progress
    from pedexo.gait import Gait

    gait = Gait.load(out)
    assert 0.41 < gait.step_period < 0.54


def test_optimize_device_mode_is_the_default(tmp_path):
    """No ``--mode``: device mode, rocker feet and GaitOptions.device(), a flag given overriding
    it; ``--mode point``: the paper's point feet and the default GaitOptions."""
    from pedexo.gait import Gait, GaitOptions, normative_torque_weights

    out = tmp_path / "device.json"
    result = run("optimize", "--max-normal-force-fraction", "1.3", "-q", "-o", str(out))
    assert result.returncode == 0, result.stderr
    gait = Gait.load(out)
    assert gait.model.foot_radius > 0
    assert tuple(gait.options["torque_weights"]) == pytest.approx(normative_torque_weights())
    assert gait.options["max_normal_force_fraction"] == 1.3
    assert gait.options["min_liftoff_margin"] == 2.0
    point = tmp_path / "point.json"
    assert main(["optimize", "--mode", "point", "-q", "-o", str(point)]) == 0
    gait = Gait.load(point)
    assert gait.model.foot_radius == 0
    assert GaitOptions.from_dict(gait.options) == GaitOptions()


def test_optimize_reports_the_exoskeletons_and_the_childs_shares(capsys):
    """The table and --json say per joint what the exoskeleton supplies and what the child
    must, and name the shortfall beyond the child's capacity set by the clinician."""
    argv = ["optimize", "--assist-fraction", "0.5", "--child-capacity", "0.2", "-q"]
    assert main(argv) == 0
    table = capsys.readouterr().out
    assert "exoskeleton supplies, stance hip: peak (N m)" in table
    assert "SHORT by" in table and "of the capacity 0.2" in table
    assert main([*argv, "--json"]) == 0
    share = json.loads(capsys.readouterr().out)["assistance"]
    assert share["fraction"] == 0.5 and share["child_capacity"] == 0.2 and not share["met"]
    exo, child, total = (np.array(share[k]) for k in ("exo_peak", "child_peak", "torque_peak"))
    np.testing.assert_allclose(exo, np.minimum(0.5 * total, 21.1), rtol=1e-9)  # 0.5 u within
    np.testing.assert_allclose(child, total - exo, rtol=1e-9)  # the peaks coincide in time


def test_optimize_failure_one_line_no_file(tmp_path):
    out = tmp_path / "gait.json"
    result = run("optimize", "--age", "8", "--max-iter", "3", "-o", str(out))
    assert result.returncode == 1  # a computation that failed
    errors = [line for line in result.stderr.splitlines() if line.startswith("pedexo optimize:")]
    assert len(errors) == 1 and "Maximum_Iterations_Exceeded" in errors[0]
    assert "largest constraint violations" in errors[0] and "Traceback" not in result.stderr
    assert not out.exists()


@pytest.fixture(scope="module")
def gait_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("gait") / "gait8.json"
    assert main(["optimize", "--age", "8", "-o", str(out)]) == 0
    return out


def test_simulate_and_play_html(gait_file, tmp_path):
    sim = tmp_path / "sim8.npz"
    result = run("simulate", str(gait_file), "--duration", "1.5", "-o", str(sim))
    assert result.returncode == 0, result.stderr
    assert "steady-state step period" in result.stdout and "0.538" in result.stdout
    page = tmp_path / "gait8.html"
    result = run("play", str(sim), "--html", str(page))
    assert result.returncode == 0, result.stderr
    assert page.stat().st_size > 500_000 and "<html" in page.read_text()[:2000].lower()


def test_missing_gait_file_is_one_line(tmp_path):
    result = run("simulate", str(tmp_path / "nope.json"))
    assert result.returncode != 0 and len(result.stderr.strip().splitlines()) == 1
    assert "cannot read" in result.stderr and "Traceback" not in result.stderr


def test_normative_prints_the_table_and_writes_the_files(gait_file, tmp_path, capsys):
    table, figure = tmp_path / "n.json", tmp_path / "n.png"
    assert main(["normative", str(gait_file), "-o", str(table), "--plot", str(figure)]) == 0
    text = capsys.readouterr().out
    assert "stance knee" in text and "N·m/kg" in text and "31.6 kg" in text
    data = json.loads(table.read_text(encoding="utf-8"))
    assert data["format"] == "pedexo-normative-comparison" and len(data["rows"]) == 12
    assert figure.read_bytes()[:4] == b"\x89PNG"
    assert main(["normative", str(gait_file), "--mass", "40", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mass"] == 40.0


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--mass", "-2"], ["mass = -2"]),
        (["--cycle-start", "0.4"], ["cycle_start = 0.4", "[0, 0.25]"]),
        (["--speed", "brisk"], ["speed = 'brisk'", "'Free'"]),
        (["-o", "OUT.txt"], [".csv", ".json"]),
        (["--plot", "OUT.pdf"], [".png"]),
    ],
)
def test_normative_bad_input_one_line_exit_2_no_file(gait_file, tmp_path, args, words):
    """A bad option fails before any work: the other (good) output is not written either."""
    args = [a.replace("OUT", str(tmp_path / "out")) for a in args]
    good = ["--plot", str(tmp_path / "n.png")] if "-o" in args else ["-o", str(tmp_path / "n.csv")]
    result = run("normative", str(gait_file), *args, *good)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pedexo normative: error:"), lines
    assert all(w in lines[0] for w in words), lines[0]
    assert list(tmp_path.iterdir()) == []


def test_normative_of_a_file_that_is_no_gait_is_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something else"}')
    result = run("normative", str(bad))
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert str(bad) in result.stderr and "Traceback" not in result.stderr


def test_urdf_export_and_play_take_json(tmp_path, capsys):
    """README: every command takes --json; those that write a file print what they wrote."""
    from .conftest import default_gait

    gait = tmp_path / "g.json"
    default_gait(8).save(gait)
    written = {
        "urdf": ["urdf", "--age", "8", "-o", str(tmp_path / "c.urdf")],
        "csv": ["export", str(gait), "-o", str(tmp_path / "w.csv"), "--steps", "2"],
        "html": ["play", str(gait), "--html", str(tmp_path / "p.html")],
    }
    for kind, args in written.items():
        assert main([*args, "--json", "-q"]) == 0
        data = json.loads(capsys.readouterr().out)
        target = next(a for a in args if a.endswith(f".{kind}"))
        assert data["format"] == kind and data["path"] == target
        assert data["bytes"] == Path(data["path"]).stat().st_size > 0
    assert main(["urdf", "--age", "8", "--json"]) == 2  # the URDF itself would be on stdout


def test_play_live_ctrl_c_exits_130_and_q_is_quiet(tmp_path, capsys, monkeypatch):
    import contextlib

    import pedexo.cli

    from .conftest import default_gait

    gait = tmp_path / "g.json"
    default_gait(8).save(gait)
    stopped = []

    class Viz:
        @contextlib.contextmanager
        def play(self, result, **options):
            yield type("Viewer", (), {"url": "http://127.0.0.1:7000/static/"})()
            stopped.append(True)

    def interrupt(seconds):
        raise KeyboardInterrupt

    monkeypatch.setattr(pedexo.cli, "viz", Viz)
    monkeypatch.setattr(pedexo.cli.time, "sleep", interrupt)
    assert main(["play", str(gait), "-q"]) == 130
    captured = capsys.readouterr()
    assert "open http" not in captured.err and captured.err.strip() == "pedexo play: interrupted"
    assert main(["play", str(gait), "--json"]) == 130
    assert json.loads(capsys.readouterr().out)["url"].startswith("http://127.0.0.1")


def test_the_actuator_limit_is_named_when_the_gait_cannot_be_met_within_it(capsys):
    """README: under the contact-valid constraints no point-foot gait of the 8-year-old stays
    within the actuator's 21.1 N m; the failure counts the last iterate's torques on the limit
    and names it as a possible cause."""
    argv = ["optimize", "--mode", "point", "--torque-limit", "21.1", "--max-iter", "150", "-q"]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Maximum_Iterations_Exceeded" in err[0], err
    assert re.search(
        r"; \d+ torque samples? on the torque limit of 21.1 N m at the last "
        r"iterate, possibly the cause",
        err[0],
    ), err[0]
