"""Every bad input is refused cleanly, across every subcommand.

Each case runs the command line in this process and asserts: the exit status (2 for usage
errors and bad input), exactly one line on stderr naming the problem, no traceback, and no new
or changed file in the working folder (no partial output, no temporary file left behind).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pedexo.cli import main

from .conftest import default_gait

HUGE = "1" + "0" * 400  # an integer above 1e308


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A folder with one good gait and simulation, and every kind of bad file."""
    root = tmp_path_factory.mktemp("inputs")
    gait = default_gait(8)
    gait.save(root / "good.json")
    good = gait.to_dict()

    def write_json(name, data):
        (root / name).write_text(json.dumps(data))

    write_json("array.json", [1, 2, 3])
    write_json("other_format.json", {**good, "format": "something-else"})
    write_json("future_version.json", {**good, "format_version": 99})
    write_json("no_q.json", {k: v for k, v in good.items() if k != "q"})
    write_json("q_shape.json", {**good, "q": [row[:3] for row in good["q"]]})
    write_json("q_text.json", {**good, "q": "not numbers"})
    nan_q = [list(row) for row in good["q"]]
    nan_q[3][1] = float("nan")
    (root / "q_nan.json").write_text(json.dumps({**good, "q": nan_q}))
    write_json("reversed_time.json", {**good, "t": good["t"][::-1]})
    huge_q = [list(row) for row in good["q"]]
    huge_q[3][1] = 1e300
    write_json("q_huge.json", {**good, "q": huge_q})
    write_json("child_height.json", {**good, "child": {**good["child"], "height": "x"}})
    write_json("options_friction.json", {**good, "options": {**good["options"], "friction": -3}})
    write_json("options_word.json", {**good, "options": {**good["options"], "nodes": "many"}})
    write_json("urdf_text.json", {**good, "urdf": "not a robot"})
    write_json("urdf_number.json", {**good, "urdf": 42})
    write_json("child_list.json", {**good, "child": [1, 2]})
    write_json("impulse_shape.json", {**good, "impulse": [1.0, 2.0, 3.0]})
    text = (root / "good.json").read_text()
    (root / "truncated.json").write_text(text[: len(text) // 2])
    (root / "latin1.json").write_bytes(b'{"format": "pedexo-gait", "x": "\xe9\xff"}')
    (root / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (root / "empty.json").write_text("")
    (root / "folder.json").mkdir()

    sim = pedexo_simulation(gait)
    sim.save(root / "good.npz")
    data = dict(np.load(root / "good.npz", allow_pickle=False))
    raw = (root / "good.npz").read_bytes()
    (root / "truncated.npz").write_bytes(raw[: len(raw) // 3])
    (root / "random.npz").write_bytes(os.urandom(4096))
    np.savez(root / "no_metadata.npz", t=data["t"])
    np.savez(root / "pickled.npz", metadata=np.array([{"a": 1}], dtype=object), t=data["t"])
    meta = json.loads(str(data["metadata"]))
    for name, change in (
        ("sim_format.npz", {"format": "pedexo-gait"}),
        ("sim_future.npz", {"format_version": 7}),
        ("sim_outcome.npz", {"outcome": "flew away"}),
    ):
        np.savez(root / name, **{**data, "metadata": np.array(json.dumps({**meta, **change}))})
    np.savez(root / "sim_q_shape.npz", **{**data, "q": data["q"][:, :3]})
    np.savez(root / "sim_nan.npz", **{**data, "u": np.full_like(data["u"], np.nan)})
    np.savez(root / "sim_time.npz", **{**data, "t": data["t"][::-1].copy()})
    huge = data["q"].copy()
    huge[3, 1] = 1e300
    np.savez(root / "sim_q_huge.npz", **{**data, "q": huge})
    np.savez(root / "sim_legs.npz", **{**data, "stance_leg": np.full(len(data["t"]), "middle")})
    np.savez(root / "sim_metadata.npz", **{**data, "metadata": np.array("{not json")})
    with zipfile.ZipFile(root / "zip_text.npz", "w") as z:
        z.writestr("metadata.npy", b"hello")
    (root / "pickle.pkl").write_bytes(pickle.dumps({"x": 1}))

    (root / "opts_bad.toml").write_text("nodes = [unclosed\n")
    (root / "opts_unknown.toml").write_text("flying = true\n")
    (root / "opts_type.toml").write_text("nodes = 'many'\n")
    (root / "opts_range.yaml").write_text("nodes: 2\n")
    (root / "opts.txt").write_text("nodes = 8\n")
    (root / "opts_latin1.toml").write_bytes(b"nodes = 8 # \xe9\xff\n")
    (root / "sim_opts_bad.yaml").write_text("duration: [1, 2\n")
    (root / "sim_opts_unknown.yaml").write_text("speed: 3\n")
    (root / "sim_opts_range.toml").write_text("[simulation]\nduration = -5\n")
    (root / "opts_pitch.toml").write_text("torso_pitch = [0.3, -0.3]\n")
    (root / "opts_word_bool.yaml").write_text('linear_controls: "no"\n')
    (root / "opts_word_bool.toml").write_text('[gait]\nbound_step_period = "false"\n')
    (root / "sim_opts_word_bool.yaml").write_text('saturate: "no"\n')
    (root / "sim_opts_engine.toml").write_text('[simulation]\nengine = "mujoco"\n')

    os.symlink(root / "good.json", root / "link.json")
    os.mkfifo(root / "fifo")
    (root / "results_of_someone").mkdir()
    (root / "results_of_someone" / "notes.txt").write_text("mine")
    (root / "a_file").write_text("x")
    return root


def pedexo_simulation(gait):
    import pedexo

    return pedexo.simulate(gait.model, gait, duration=0.3, check_stance_force=False)


def _snapshot(root: Path) -> dict[str, tuple[int, int, int]]:
    out = {}
    for path in sorted(root.rglob("*")):
        info = path.lstat()
        out[str(path.relative_to(root))] = (info.st_mtime_ns, info.st_size, info.st_mode)
    return out


def _run(args: list[str], cwd: Path) -> tuple[int, str, str]:
    stdout, stderr = io.StringIO(), io.StringIO()
    previous = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                code = main(args)
            except SystemExit as exit_:  # argparse's usage errors
                code = exit_.code if isinstance(exit_.code, int) else 2
    finally:
        os.chdir(previous)
    return code, stdout.getvalue(), stderr.getvalue()


CHILD = [
    ["--age", "5"],
    ["--age", "12"],
    ["--age", "abc"],
    ["--age", "nan"],
    ["--age", "inf"],
    ["--age", "-8"],
    ["--age", HUGE],
    ["--height", "1.3"],
    ["--mass", "30"],
    ["--height", "-1", "--mass", "30"],
    ["--height", "1.3", "--mass", "1e9"],
    ["--height", "1.3", "--mass", "nan"],
    ["--hip-width", "0.1"],
    ["--hip-width", "0.5"],
    ["--thigh-length", "0.2"],
    ["--thigh-length", "0.5"],
    ["--thigh-length", HUGE],
    ["--age", "8", "--child-thigh-length", "-0.3"],
    ["--age", "8", "--child-hip-width", "0.4"],
    ["--age", "1e999"],
    ["--age", "8", "--child-thigh-length", "nan"],
]

OUTPUTS = ["folder.json", "", "/proc/pedexo/x", "link.json", "fifo", "missing_dir/x", "/dev/null"]

CASES: list[tuple[str, list[str]]] = []
CASES += [("urdf", ["urdf", *a]) for a in CHILD]
CASES += [("urdf -o", ["urdf", "-o", o]) for o in OUTPUTS]
FEET = [
    ["--foot", "flat"],
    ["--foot", "rocker", "--rocker-radius", "5"],
    ["--foot", "rocker", "--rocker-radius", "0"],
    ["--foot", "rocker", "--rocker-radius", "nan"],
    ["--rocker-radius", "0.2"],  # a radius without rocker feet
]
CASES += [("urdf feet", ["urdf", "--age", "8", *a]) for a in FEET]
OPTIMIZE_FEET = [*FEET[1:4], ["--mode", "point", "--rocker-radius", "0.2"], ["--mode", "ankle"]]
CASES += [("optimize feet", ["optimize", "--age", "8", *a]) for a in OPTIMIZE_FEET]
CASES += [("params", ["params", *a]) for a in CHILD[:8]]
CASES += [
    ("optimize", ["optimize", *a])
    for a in (
        ["--nodes", "2"],
        ["--nodes", "1000"],
        ["--nodes", "x"],
        ["--nodes", HUGE],
        ["--method", "euler"],
        ["--degree", "0"],
        ["--max-iter", "-1"],
        ["--tol", "0"],
        ["--friction", "-1"],
        ["--clearance", "1"],
        ["--n-sd", "-1"],
        ["--torque-limit", "-5"],
        ["--weights", "1", "1", "1"],
        ["--weights", "0", "1", "1", "1"],
        ["--mesh", "hex"],
        ["--speed", "Sprint"],
        ["--torque-regularization", "-1"],
        ["--age", "20"],
        ["--options", "nope.toml"],
        ["--options", "opts_bad.toml"],
        ["--options", "opts_unknown.toml"],
        ["--options", "opts_type.toml"],
        ["--options", "opts_range.yaml"],
        ["--options", "opts.txt"],
        ["--options", "opts_latin1.toml"],
        ["--options", "opts_pitch.toml"],
        ["--options", "opts_word_bool.yaml"],
        ["--options", "opts_word_bool.toml"],
        ["--max-velocity", "-1"],
        ["--max-velocity", "nan"],
        ["--max-velocity", "0"],
        ["--torso-pitch", "0.35", "-0.35"],
        ["--torso-pitch", "nan", "0.3"],
        ["--min-normal-force", "nan"],
        ["--min-liftoff-velocity", "nan"],
        ["--min-phase-rate", "nan"],
        ["--weights", "1", "1", "1", "nan"],
        ["--weights", "1", "1", "1", "inf"],
        ["--max-iter", "0"],
        ["--friction", "0"],
        ["--min-normal-force-fraction", "2"],
        ["--max-touchdown-velocity", "0.8", "nan"],
        ["--motor-power", "0"],
        ["--motor-continuous-torque", "-1"],
        *(["-o", o] for o in OUTPUTS),
    )
]
GAIT_FILES = [
    "nope.json",
    "folder.json",
    "array.json",
    "other_format.json",
    "future_version.json",
    "no_q.json",
    "q_shape.json",
    "q_text.json",
    "q_nan.json",
    "reversed_time.json",
    "urdf_text.json",
    "urdf_number.json",
    "child_list.json",
    "impulse_shape.json",
    "truncated.json",
    "latin1.json",
    "deep.json",
    "empty.json",
    "pickle.pkl",
    "q_huge.json",
    "child_height.json",
    "options_friction.json",
    "options_word.json",
]
CASES += [("simulate gait", ["simulate", g]) for g in GAIT_FILES]
CASES += [
    ("simulate", ["simulate", "good.json", *a])
    for a in (
        ["--duration", "-1"],
        ["--duration", "1e9"],
        ["--duration", "x"],
        ["--control-rate", "0.1"],
        ["--ground-friction", "-1"],
        ["--ground-friction", "nan"],
        ["--integrator", "Euler"],
        ["--max-steps", "0"],
        ["--push", "1"],
        ["--rtol", "x"],
        ["--controller", "xyz"],
        ["--options", "sim_opts_bad.yaml"],
        ["--options", "sim_opts_unknown.yaml"],
        ["--options", "sim_opts_range.toml"],
        ["--options", "sim_opts_word_bool.yaml"],
        ["--max-step", "0"],
        ["--max-step", "-0.01", "-o", "good.npz"],  # an existing output stays as it was
        ["--atol", "-1", "-o", "good.npz"],
        ["--rtol", "nan"],
        ["--rtol", "0"],
        ["--push", "-1", "5"],
        ["--push", "9", "5"],
        ["--fall-pitch", "0"],
        ["--scuff-tolerance", "-1"],
        ["--fall-height", "inf"],
        ["--plots", "a_file"],
        ["-o", "-"],
        *(["-o", o] for o in OUTPUTS),
    )
]
CASES += [("stability", ["stability", g]) for g in GAIT_FILES[:6]]
CASES += [
    ("stability", ["stability", "good.json", *a])
    for a in (
        ["--controller", "xyz"],
        ["--ground-friction", "nan"],
        ["--duration", "3"],
        ["--engine", "mujoco"],
        ["--options", "sim_opts_engine.toml"],
        ["--atol", "-1"],
        ["--max-step", "0"],
    )
]
SIM_FILES = [
    "truncated.npz",
    "random.npz",
    "no_metadata.npz",
    "pickled.npz",
    "sim_format.npz",
    "sim_future.npz",
    "sim_outcome.npz",
    "sim_q_shape.npz",
    "sim_nan.npz",
    "sim_time.npz",
    "sim_legs.npz",
    "sim_metadata.npz",
    "sim_q_huge.npz",
    "zip_text.npz",
    "nope.npz",
]
CASES += [("play", ["play", f, "--html", "page.html"]) for f in SIM_FILES + GAIT_FILES[:4]]
CASES += [("play --html", ["play", "good.json", "--html", o]) for o in OUTPUTS[:6]]
CASES += [("export", ["export", f, "-o", "walk.csv"]) for f in SIM_FILES[:6] + GAIT_FILES[:4]]
CASES += [
    ("export", ["export", "good.json", *a])
    for a in (
        ["-o", "walk.txt"],
        ["-o", "walk.csv", "--format", "xls"],
        ["-o", "walk.mot", "--steps", "0"],
        ["-o", "walk.mot", "--steps", "100000"],
        ["-o", "walk.mot", "--opensim-model", "foo"],
        *(["-o", o] for o in OUTPUTS[:6]),
    )
]
CASES += [("export sim", ["export", "good.npz", "-o", "walk.mot", "--steps", "3"])]
CASES += [  # a suffix that contradicts the format written
    ("suffix", ["optimize", "--age", "8", "-o", "g.npz"]),
    ("suffix", ["simulate", "good.json", "-o", "s.json"]),
    ("suffix", ["urdf", "--age", "8", "-o", "x.json"]),
    ("suffix", ["export", "good.npz", "-o", "e.csv", "--format", "mat"]),
    ("suffix", ["export", "good.json", "-o", "e.mot", "--format", "csv"]),
]

CASES += [
    ("reproduce", ["reproduce", *a])
    for a in (
        ["--age", "5"],
        ["--age", "x"],
        ["--out", "a_file"],
        ["--out", "results_of_someone"],
        ["--age", HUGE],
    )
]
CASES += [("usage", a) for a in ([], ["fly"], ["urdf", "--foo"], ["simulate"], ["export", "x"])]


CASES += [  # the plots folder is checked with the other outputs, before the walk
    ("simulate --plots", ["simulate", "good.json", "--duration", "0.3", "--plots", p, *o])
    for p in ("", "a_file/plots", "a_file")
    for o in ([], ["-o", "s.npz"])
]


def test_there_are_enough_cases():
    assert len(CASES) >= 100
    assert {args[0] for _, args in CASES if args} >= {
        "urdf",
        "params",
        "optimize",
        "simulate",
        "stability",
        "play",
        "export",
        "reproduce",
    }


@pytest.mark.parametrize(
    "args", [args for _, args in CASES], ids=[f"{k}:{' '.join(a)[:60]}" for k, a in CASES]
)
def test_bad_input_is_one_line_and_exit_2(files, args):
    before = _snapshot(files)
    code, _stdout, stderr = _run(args, files)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert code == 2, (code, stderr)
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr and "allow_pickle" not in stderr
    assert len(lines[0]) < 400, lines[0]
    assert _snapshot(files) == before


@pytest.mark.parametrize(
    "args",
    [
        ["urdf", "--age", "8", "--bogus"],
        ["stability", "good.json", "--bar", "1"],
        ["play", "x", "y"],
    ],
)
def test_unknown_arguments_name_the_subcommand(files, args):
    code, _stdout, stderr = _run(args, files)
    assert code == 2
    assert stderr.startswith(f"pedexo {args[0]}: error: unrecognized arguments"), stderr


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["optimize", "--age", "8", "-o", "g.npz"], ".json"),
        (["simulate", "good.json", "-o", "s.json"], ".npz"),
        (["urdf", "--age", "8", "-o", "x.json"], ".urdf"),
        (["export", "good.npz", "-o", "e.csv", "--format", "mat"], ".mat"),
    ],
)
def test_a_suffix_that_contradicts_the_format_names_the_expected_one(files, args, expected):
    code, _stdout, stderr = _run(args, files)
    assert code == 2 and f"ending in {expected}" in stderr, stderr


def test_simulate_plots_are_a_complete_set_or_none(files, tmp_path, monkeypatch):
    """Ctrl-C while the figures are drawn leaves none of them (and no temporary folder)."""
    import pedexo.cli

    class Viz:
        def save_all_plots(self, sim, gait, directory):
            for name in ("reference_gait", "joint_angles"):
                (Path(directory) / f"{name}.png").write_bytes(b"\x89PNG")
            raise KeyboardInterrupt

    monkeypatch.setattr(pedexo.cli, "viz", Viz)
    plots = tmp_path / "plots"
    args = ["simulate", "good.json", "--duration", "0.3", "--no-contact-check"]
    code, _stdout, stderr = _run([*args, "--plots", str(plots)], files)
    assert code == 130 and not plots.exists() and list(tmp_path.iterdir()) == [], stderr
    plots.mkdir()
    (plots / "joint_angles.png").write_bytes(b"old")
    code, _stdout, stderr = _run([*args, "--plots", str(plots)], files)
    assert code == 130 and [p.name for p in plots.iterdir()] == ["joint_angles.png"], stderr
    assert (plots / "joint_angles.png").read_bytes() == b"old"


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["simulate", "q_huge.json"], ["q_huge.json: q[3][1]:", "1e+300"]),
        (["normative", "child_height.json"], ["child_height.json: child.height:", "a number"]),
        (["simulate", "options_friction.json"], ["options:", "friction = -3", "(0, 2]"]),
        (["export", "options_word.json", "-o", "w.csv"], ["options:", "nodes = 'many'"]),
        (["export", "sim_q_huge.npz", "-o", "w.csv"], ["sim_q_huge.npz: q[3][1]:"]),
    ],
)
def test_a_corrupt_entry_is_named_with_its_file(files, args, words):
    code, _stdout, stderr = _run(args, files)
    assert code == 2 and all(w in stderr for w in words), stderr


@pytest.mark.parametrize(
    ("args", "named", "not_named"),
    [
        (["optimize", "--friction", "0"], "friction = 0 is outside the allowed range (0, 2]", ""),
        (["optimize", "--friction", "0"], "friction = 0", "design_friction"),
        (  # device mode's own bound is not the user's: the option given is named
            ["optimize", "--min-normal-force-fraction", "2"],
            "min_normal_force_fraction = 2 is outside the allowed range [0, 1.2]",
            "max_normal_force_fraction = 1.2 is",
        ),
        (
            ["optimize", "--mode", "point", "--min-normal-force-fraction", "2"],
            "min_normal_force_fraction = 2 is outside the allowed range [0, 1.5]",
            "max_normal_force_fraction = 1.5 is",
        ),
        (["optimize", "--max-velocity", "0"], "max_velocity = 0 rad/s", ""),
        (["optimize", "--torso-pitch", "0.35", "-0.35"], "torso_pitch upper bound = -0.35", ""),
        (
            ["optimize", "--max-iter", "0"],
            "max_iter = 0 is outside the allowed range [1, 100000]",
            "",
        ),
        (["optimize", "--options", "opts_word_bool.yaml"], "expected true or false", ""),
        (["params", "--age", "8", "--child-thigh-length", "0.1"], "child's thigh length = 0.1", ""),
        (["params", "--age", "8", "--child-hip-width", "0.4"], "child's hip width = 0.4", ""),
        (["params", "--age", "nan"], "age = nan yr is outside the allowed range [6, 11] yr", ""),
        (
            ["params", "--age", "1e999"],
            "age = 1e999 yr is outside the allowed range [6, 11]",
            "inf",
        ),
        (["simulate", "good.json", "--max-step", "0"], "max_step = 0 s is outside", ""),
        (["simulate", "good.json", "--push", "-1", "5"], "push time = -1 s", ""),
        (["stability", "good.json", "--engine", "mujoco"], "rigid hybrid model", ""),
    ],
)
def test_the_message_names_the_option_given(files, args, named, not_named):
    code, _stdout, stderr = _run(args, files)
    assert code == 2, stderr
    assert named in stderr, stderr
    if not_named:
        assert not_named not in stderr, stderr
