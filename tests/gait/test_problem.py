"""Build once, solve many: the parametric NLP against the direct build, warm against cold."""

from __future__ import annotations

import dataclasses
import functools
import pickle

import numpy as np
import pytest

import pedexo
from pedexo import native
from pedexo.dynamics.biped import BipedModel
from pedexo.gait import GaitOptions, GaitProblem
from pedexo.gait.optimization import direct_solution
from pedexo.gait.problem import COMPILE_AFTER, _torque_hint, built_problem, clear_problem_cache

from ..conftest import default_gait

# The default options without the lazy no-lift-off pass: one NLP, the same in both builds.
ONE_PASS = GaitOptions(min_liftoff_margin=None)


@functools.cache
def setup(age: float, foot: str = "point") -> tuple[pedexo.Child, BipedModel]:
    child = pedexo.Child.from_age(age)
    return child, BipedModel.from_child(child, pedexo.fit_exoskeleton(child), foot=foot)


def assert_same_gait(gait, T, Z, *, q_tol=1e-6):
    """Two solutions of one NLP agree to IPOPT's tolerance (tol 1e-8 on the scaled KKT
    error: joint angles to ~1e-7 rad, torques to ~1e-5 N·m)."""
    assert gait.step_period == pytest.approx(T, abs=1e-8)
    np.testing.assert_allclose(gait.q, Z[:, 0:5], atol=q_tol)
    np.testing.assert_allclose(gait.dq, Z[:, 5:10], atol=100 * q_tol)
    np.testing.assert_allclose(gait.u, Z[:, 15:19], atol=1e-3, rtol=1e-5)


@pytest.mark.parametrize(
    ("age", "foot", "overrides"),
    [
        (6, "point", {}),
        (11, "rocker", {"n_sd": 1.8, "clearance": 0.03, "torque_limit": 150.0}),
    ],
)
def test_parametric_problem_matches_the_direct_build(age, foot, overrides):
    """A problem built for the 8-year-old solves another child (another URDF: lengths,
    masses, inertias, exoskeleton parts; and other bounds) to the same gait as the NLP built
    directly for that child with its numbers baked in (the reference transcription)."""
    options = dataclasses.replace(ONE_PASS, **overrides)
    problem = GaitProblem(options)
    problem.build(setup(8, foot)[1])  # the build this solve reuses
    child, model = setup(age, foot)
    gait = problem.solve(model, child)
    assert gait.stats["problem_reused"] and not gait.stats["warm_start"]
    tr, sol, stats = direct_solution(model, child, options=options)
    assert stats["success"]
    T, Z = tr.unpack(sol["x"])
    assert_same_gait(gait, T, Z)
    assert gait.stats["objective"] == pytest.approx(float(sol["f"]), rel=1e-8)
    assert gait.stats["variables"] == tr.x.numel()
    assert gait.stats["constraints"] == tr.g.numel()


def test_warm_start_gives_the_cold_gait_in_fewer_iterations():
    """The 9-year-old from the 8-year-old's gait: the same gait (to the solver's tolerance)
    as from the reference guess, in fewer IPOPT iterations."""
    neighbour = default_gait(8)
    child, model = setup(9)
    problem = GaitProblem()
    cold = problem.solve(model, child)
    warm = problem.solve(model, child, initial=neighbour)
    assert warm.stats["warm_start"] and not cold.stats["warm_start"]
    assert warm.stats["problem_reused"]
    Z = np.hstack([cold.q, cold.dq, cold.ddq, cold.u])
    assert_same_gait(warm, cold.step_period, Z)
    assert warm.stats["objective"] == pytest.approx(cold.stats["objective"], rel=1e-8)
    assert warm.stats["iterations"] < cold.stats["iterations"]


def test_warm_start_from_another_mesh_is_interpolated():
    """A neighbour on another mesh starts the solve from its interpolation: exact on the
    same points, the neighbour's motion (to interpolation error) on others."""
    neighbour = default_gait(8)
    model = setup(8)[1]
    coarse = dataclasses.replace(ONE_PASS, nodes=12)
    built, _ = built_problem(coarse, model)
    tr = built.transcription
    bounds = tr.bounds(model, {"step_length": (0.3, 0.6), "step_period": (0.3, 0.7)}, coarse)
    Z = np.hstack([neighbour.q, neighbour.dq, neighbour.ddq, neighbour.u])
    x0 = tr.guess_from(neighbour.step_period, neighbour.t, Z, bounds)
    T0, Z0 = tr.unpack(x0)
    assert neighbour.step_period == T0
    s = tr.tau
    expected = np.column_stack([np.interp(s, neighbour.t / T0, c) for c in neighbour.q.T])
    np.testing.assert_allclose(Z0[:, :5], np.clip(expected, bounds.lbx[1:6], bounds.ubx[1:6]))
    same = built_problem(ONE_PASS, model)[0].transcription
    bounds = same.bounds(model, {"step_length": (0.3, 0.6), "step_period": (0.3, 0.7)}, ONE_PASS)
    _, Z1 = same.unpack(same.guess_from(neighbour.step_period, neighbour.t, Z, bounds))
    np.testing.assert_array_equal(Z1, np.clip(Z, bounds.lbx[1:20], bounds.ubx[1:20]))


def test_results_do_not_depend_on_which_child_built_the_problem():
    """Reproducible whatever the process did before: a build made for the 8-year-old and a
    fresh build for the 9-year-old give the 9-year-old bit-identical gaits."""
    child, model = setup(9)
    problem = GaitProblem(ONE_PASS)
    problem.build(setup(8)[1])
    reused = problem.solve(model, child)
    assert reused.stats["problem_reused"]
    clear_problem_cache()
    fresh = problem.solve(model, child)
    assert not fresh.stats["problem_reused"] and fresh.stats["build_time"] > 0
    for name in ("t", "q", "dq", "ddq", "u", "stance_force"):
        np.testing.assert_array_equal(getattr(fresh, name), getattr(reused, name), name)


def test_structural_and_bound_options():
    """Bound-only options share a build; structural ones do not."""
    model = setup(8)[1]
    base, _ = built_problem(ONE_PASS, model)
    for overrides in ({"n_sd": 1.0}, {"torque_limit": 90.0}, {"clearance": 0.05}):
        assert built_problem(dataclasses.replace(ONE_PASS, **overrides), model)[0] is base
    for overrides in ({"nodes": 14}, {"torque_regularization": 1e-3}, {"design_friction": 0.3}):
        other = built_problem(dataclasses.replace(ONE_PASS, **overrides), model)[0]
        assert other is not base
        # the C build's key is the per-point pieces' graphs: the number of points and the
        # objective's weights do not enter them (one C library), the design friction does
        assert (other.key == base.key) == ("design_friction" not in overrides), overrides


def test_problem_pickles_as_its_options():
    problem = GaitProblem(nodes=18, torque_limit=120.0)
    copy = pickle.loads(pickle.dumps(problem))
    assert copy.options == problem.options
    assert len(pickle.dumps(problem)) < 2000  # no CasADi objects travel


def test_a_failed_warm_start_is_solved_cold():
    """A neighbour that IPOPT cannot start from (NaN torques) costs the warm attempt, then
    the case is solved cold: the same gait as a cold solve, bit for bit."""
    neighbour = dataclasses.replace(default_gait(8), u=np.full_like(default_gait(8).u, np.nan))
    child, model = setup(8)
    problem = GaitProblem()
    gait = problem.solve(model, child, initial=neighbour)
    assert not gait.stats["warm_start"]
    cold = problem.solve(model, child)
    np.testing.assert_array_equal(gait.q, cold.q)
    np.testing.assert_array_equal(gait.u, cold.u)
    assert gait.stats["iterations"] >= cold.stats["iterations"]


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_the_c_build_of_the_pieces_gives_the_virtual_machines_numbers(tmp_path, monkeypatch):
    """After COMPILE_AFTER solves the per-point pieces are compiled in the background (into
    an empty cache here) and used from the next solve: the C build runs the virtual machine's
    operations in the same order, so the pieces agree bit for bit at random points and the
    gait is the virtual machine's, bit for bit, in as many iterations."""
    monkeypatch.setenv("PEDEXO_CACHE", str(tmp_path / "cache"))
    clear_problem_cache()
    problem = GaitProblem(ONE_PASS)
    child, model = setup(7)
    built, _ = built_problem(ONE_PASS, model)
    vm = [problem.solve(setup(a)[1], setup(a)[0]) for a in (7, 8, 9, 10)[:COMPILE_AFTER]]
    assert {g.stats["nlp_backend"] for g in vm} == {"vm"}
    assert not list((tmp_path / "cache").glob("gait-*.so"))  # the compiler runs meanwhile
    built.wait_for_compiler()
    assert len(list((tmp_path / "cache").glob("gait-*.so"))) == 1
    assert (tmp_path / "cache").stat().st_mode & 0o777 == 0o700
    c = problem.solve(model, child)
    assert c.stats["nlp_backend"] == "c" == built.backend
    for name in ("t", "q", "dq", "ddq", "u", "stance_force"):
        np.testing.assert_array_equal(getattr(c, name), getattr(vm[0], name), name)
    assert c.stats["iterations"] == vm[0].stats["iterations"]
    assert c.stats["objective"] == vm[0].stats["objective"]

    compiled = native.load_cached(built.pieces(), "gait", built.key)
    assert compiled is not None
    rng = np.random.default_rng(0)
    for f_vm, f_c in zip(built.pieces(), compiled, strict=True):
        for _ in range(3):
            args = [rng.uniform(0.2, 1.5, f_vm.size_in(i)) for i in range(f_vm.n_in())]
            for a, b in zip(f_vm.call(args), f_c.call(args), strict=True):
                assert a.sparsity() == b.sparsity()
                np.testing.assert_array_equal(a.nonzeros(), b.nonzeros())
    # a new process (an emptied problem cache) takes the cached build at once; without a
    # compiler (PEDEXO_CC empty) it stays in the virtual machine, cached build or not
    clear_problem_cache()
    assert built_problem(ONE_PASS, model)[0].backend == "c"
    monkeypatch.setenv("PEDEXO_CC", "")
    clear_problem_cache()
    assert built_problem(ONE_PASS, model)[0].backend == "vm"
    clear_problem_cache()


@pytest.mark.skipif(native.compiler() is None, reason="no C compiler")
def test_a_build_another_process_compiles_is_loaded_when_it_appears(tmp_path, monkeypatch):
    """While another process holds the claim on the C build (its lock file), this one does
    not compile: it solves in the virtual machine and takes the build into use at the first
    solve after it appears (the same gait, bit for bit)."""
    monkeypatch.setenv("PEDEXO_CACHE", str(tmp_path / "cache"))
    clear_problem_cache()
    problem = GaitProblem(ONE_PASS)
    child, model = setup(8)
    built, _ = built_problem(ONE_PASS, model)
    target = native.library_path("gait", built.key)
    assert target is not None
    target.with_name(target.name + ".lock").touch()  # another process compiles
    vm = [problem.solve(model, child) for _ in range(COMPILE_AFTER + 1)]
    assert {g.stats["nlp_backend"] for g in vm} == {"vm"} and not target.exists()
    assert native.compile_functions(built.pieces(), "gait", built.key) is not None  # it ends
    c = problem.solve(model, child)
    assert c.stats["nlp_backend"] == "c"
    np.testing.assert_array_equal(c.q, vm[0].q)
    np.testing.assert_array_equal(c.u, vm[0].u)
    clear_problem_cache()


def test_the_motor_limits_are_rows_of_both_builds():
    """``motor_power`` and ``motor_continuous_torque`` bound each joint's |u q̇| at every point
    and each motor's RMS over a stride: the parametric build and the direct one give the same
    gait with both limits active, and the gait meets them by its own samples (the power) and
    by Gait.rms_torques's trapezoid (the RMS)."""
    options = GaitOptions.device(
        min_liftoff_margin=None, motor_power=80.0, motor_continuous_torque=7.0
    )
    child, model = setup(8, "rocker")
    gait = GaitProblem(options).solve(model, child)
    tr, sol, stats = direct_solution(model, child, options=options)
    assert stats["success"]
    T, Z = tr.unpack(sol["x"])
    assert_same_gait(gait, T, Z)
    power = np.abs(gait.u * gait.dq[:, 1:5]).max(axis=0)
    rms = gait.rms_torques()
    motor = np.sqrt((rms[:2] ** 2 + rms[2:] ** 2) / 2)  # hip, knee: stance then swing
    assert power.max() == pytest.approx(80.0, rel=1e-6)
    assert motor[0] == pytest.approx(7.0, rel=1e-6) and motor[1] <= 7.0
    active = gait.stats["active_constraints"]
    assert "motor_power[1] (upper)" in active and "motor_rms_hip (upper)" in active


def test_failure_hint_counts_the_torques_on_their_bounds():
    """The failure message's word on the torque bounds follows the last iterate's torques:
    none on them, some on them after an infeasible stop (the likely cause), some after another
    stop (a possible one), and nothing without bounds. "On" is within 0.1 % (IPOPT's iterates
    stay inside their bounds)."""
    bounds = np.array([20.0, 10.0, 20.0, 10.0])
    u = np.zeros((6, 4))
    assert _torque_hint(bounds, u, "Infeasible_Problem_Detected") == (
        "; no torque of the last iterate is on the torque bounds of 20/10/20/10 N m (per joint)"
    )
    u[1, 0] = 0.998 * 20.0  # near, not on
    assert _torque_hint(bounds, u, "Infeasible_Problem_Detected").startswith("; no torque")
    u[2, 1], u[4, 2] = -10.0, 0.9995 * 20.0
    assert _torque_hint(bounds, u, "Infeasible_Problem_Detected").startswith(
        "; 2 torque samples on the torque bounds of 20/10/20/10 N m (per joint) at the last "
        "iterate, the likely cause"
    )
    assert _torque_hint(np.full(4, 20.0), u, "Maximum_Iterations_Exceeded") == (
        "; 1 torque sample on the torque limit of 20 N m at the last iterate, possibly the cause"
    )
    assert _torque_hint(np.full(4, np.inf), u, "Maximum_Iterations_Exceeded") == ""
