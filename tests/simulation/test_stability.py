"""Poincaré return map: Newton fixed points, finite-difference Jacobians, classification.

Independent truths: analytic test maps with prescribed eigenvalues (a stable and an unstable
fixed point); hybrid zero dynamics theory (under input-output linearization the return map's
eigenvalue along the manifold is δ_zero², from the angular momenta at the impact, and the
periodic orbit is the optimized step); the exact affine recursion of σ²/2 on the manifold.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from pedexo.errors import InvalidInputError, OutOfRangeError, SolverError
from pedexo.simulation import simulate
from pedexo.simulation.controllers import FeedforwardPD, PhasePD
from pedexo.simulation.iofl import IOFL
from pedexo.simulation.stability import (
    fixed_point,
    jacobian_fd,
    poincare_analysis,
    zero_dynamics_eigenvalue,
)

from ..conftest import default_gait, paper_gait


def _gait8():
    return default_gait(8)


@functools.cache
def _iofl_analysis():
    # delta 1e-3, not 1e-4: at rtol 1e-8 the step-size choices of the integrator make the
    # finite differences' noise ~rtol/delta; with 1e-4 the eigenvalue along the manifold moved
    # by up to 5e-3 when the gait's dq changed by 5e-12 rad/s (1e-5 to 2e-4 with 1e-3)
    gait = _gait8()
    return poincare_analysis(
        gait.model, gait, IOFL(gait), warmup_steps=0, rtol=1e-8, atol=1e-10, delta=1e-3
    )


_MODES = {
    "default": lambda: (_gait8(), None, {}),
    "paper": lambda: (paper_gait(8), PhasePD(paper_gait(8)), {"check_stance_force": False}),
}


@functools.cache
def _exact(mode: str):
    gait, law, options = _MODES[mode]()
    return poincare_analysis(gait.model, gait, law, **options)


def _test_map(eigenvalues, seed=0):
    """A nonlinear map of R^n with fixed point z* and Jacobian V diag(λ) V⁻¹ there."""
    lam = np.asarray(eigenvalues)
    n = len(lam)
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(n, n)) + 3 * np.eye(n)
    # real block form for complex pairs
    Lam = np.zeros((n, n))
    i = 0
    while i < n:
        if np.iscomplex(lam[i]):
            a, b = lam[i].real, lam[i].imag
            Lam[i : i + 2, i : i + 2] = [[a, b], [-b, a]]
            i += 2
        else:
            Lam[i, i] = lam[i].real
            i += 1
    A = V @ Lam @ np.linalg.inv(V)
    z_star = rng.normal(size=n)

    def P(z):
        d = z - z_star
        return z_star + A @ d + 0.3 * d**2 - 0.1 * np.roll(d, 1) * d

    return P, A, z_star


def test_jacobian_fd_against_an_analytic_jacobian():
    def f(z):
        return np.array([np.sin(z[0]) * z[1], z[0] ** 2 + np.exp(z[1]), z[0] * z[1] * z[2]])

    z = np.array([0.3, -0.7, 1.9])
    exact = np.array(
        [
            [np.cos(z[0]) * z[1], np.sin(z[0]), 0.0],
            [2 * z[0], np.exp(z[1]), 0.0],
            [z[1] * z[2], z[0] * z[2], z[0] * z[1]],
        ]
    )
    np.testing.assert_allclose(jacobian_fd(f, z), exact, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize(
    ("eigenvalues", "stable"),
    [
        ([0.6, -0.45, 0.3 + 0.5j, 0.3 - 0.5j, 0.05], True),
        ([1.6, 0.5, -0.2, 0.1 + 0.3j, 0.1 - 0.3j], False),
        ([0.9, -1.2, 0.4, 0.0, 0.7], False),
    ],
)
def test_fixed_point_and_classification_of_test_maps(eigenvalues, stable):
    P, A, z_star = _test_map(eigenvalues)
    start = z_star + 0.05 * np.arange(1, len(z_star) + 1) / len(z_star)
    result = fixed_point(P, start, tol=1e-12)
    np.testing.assert_allclose(result.z, z_star, atol=1e-10)
    np.testing.assert_allclose(result.jacobian, A, atol=1e-7)
    found = np.sort_complex(np.linalg.eigvals(result.jacobian))
    np.testing.assert_allclose(found, np.sort_complex(np.asarray(eigenvalues, complex)), atol=1e-6)
    radius = np.max(np.abs(found))
    assert bool(radius < 1) == stable
    assert result.iterations >= 1 and result.residual <= 1e-12


def test_fixed_point_reports_failure():
    with pytest.raises(SolverError, match="singular"):
        fixed_point(lambda z: z + np.array([1e-3, 0.0]), np.zeros(2))  # J = I everywhere
    with pytest.raises(SolverError, match="no convergence"):
        fixed_point(lambda z: z + 1.0 + 0.5 * np.sin(50 * z), np.zeros(1), max_iterations=3)


def test_iofl_gait_is_stable_with_the_zero_dynamics_eigenvalue():
    gait = _gait8()
    result = _iofl_analysis()
    # the periodic orbit of the hybrid zero dynamics is the optimized step
    np.testing.assert_allclose(
        result.fixed_point, np.concatenate([gait.q[-1], gait.dq[-1]]), atol=1e-3
    )
    assert result.step_period == pytest.approx(gait.step_period, abs=1e-4)
    # one eigenvalue along the manifold, δ_zero²; the transverse ones decay like e^(−T/ε)
    delta2 = zero_dynamics_eigenvalue(gait.model, result.fixed_point)
    moduli = np.abs(result.eigenvalues)
    assert result.eigenvalues[0].imag == pytest.approx(0.0, abs=1e-6)
    assert result.eigenvalues[0].real == pytest.approx(delta2, abs=3e-3)
    assert np.all(moduli[1:] < 0.05)
    assert result.spectral_radius == pytest.approx(moduli[0])
    assert result.stable is bool(delta2 < 1)
    assert result.impact["valid"]
    assert result.jacobian.shape == (9, 9) and 0 <= result.chart_index < 5
    json.dumps(result.to_dict())


def test_zero_dynamics_recursion_on_the_manifold():
    """Scaling the initial rates keeps the state on the manifold; under IOFL σ⁻²/2 then obeys
    ζ_{k+1} = δ² ζ_k − V exactly, so successive differences shrink by δ²."""
    gait = _gait8()
    model = gait.model
    io = IOFL(gait)
    dq0 = 1.03 * gait.dq[0]
    e, e_dot = io.error(gait.q[0], dq0)
    np.testing.assert_allclose(np.concatenate([e, e_dot]), 0.0, atol=1e-9)
    sim = simulate(
        model,
        gait,
        io,
        duration=3.5 * gait.step_period,
        dq0=dq0,
        check_stance_force=False,
        rtol=1e-10,
        atol=1e-12,
    )
    assert len(sim.pre_impact_states) >= 3
    zeta = []
    for x in sim.pre_impact_states[:3]:
        qe, dqe = model.extended_state(x[:5], x[5:])
        zeta.append(0.5 * model.angular_momentum(qe, dqe, np.zeros(2)) ** 2)
    ratio = (zeta[2] - zeta[1]) / (zeta[1] - zeta[0])
    delta2 = zero_dynamics_eigenvalue(model, np.concatenate([gait.q[-1], gait.dq[-1]]))
    assert ratio == pytest.approx(delta2, abs=2e-3)
    assert abs(zeta[1] - zeta[0]) > 1e-3  # the perturbation is visible


def test_paper_pd_gait_eigenvalue_matches_the_simulated_convergence():
    """The default PD closed loop: stable fixed point; a perturbed run converges to its period
    with successive deviations shrinking by the dominant (real) eigenvalue."""
    gait = _gait8()
    model = gait.model
    result = _exact("default")
    lam = result.eigenvalues[0]
    assert abs(lam.imag) < 1e-6 and result.stable
    assert abs(result.eigenvalues[1]) < 0.5 * abs(lam)  # a clear dominant mode
    x_plus = result.post_impact_state
    ratios = []
    for scale in (1.001, 0.999):  # the mean of ± perturbations cancels the quadratic term
        sim = simulate(
            model,
            gait,
            duration=8 * result.step_period,
            q0=x_plus[:5],
            dq0=scale * x_plus[5:],
            check_stance_force=False,
            rtol=1e-9,
            atol=1e-11,
        )
        deviation = sim.step_periods - result.step_period
        assert np.all(np.abs(deviation[:7]) > 1e-5)
        ratios.append(deviation[3:7] / deviation[2:6])
    np.testing.assert_allclose(np.mean(ratios, axis=0), lam.real, atol=5e-3)
    # without the perturbation the fixed point repeats itself
    same = simulate(
        model,
        gait,
        duration=1.5 * result.step_period,
        q0=x_plus[:5],
        dq0=x_plus[5:],
        check_stance_force=False,
        rtol=1e-10,
        atol=1e-12,
    )
    assert same.step_periods[0] == pytest.approx(result.step_period, abs=1e-6)
    np.testing.assert_allclose(same.pre_impact_states[0], result.fixed_point, atol=1e-5)


def test_poincare_rejects_time_dependent_options():
    gait = _gait8()
    for option in ({"control_rate": 1000.0}, {"push": (1.0, 5.0)}):
        with pytest.raises(InvalidInputError):
            poincare_analysis(gait.model, gait, **option)
    with pytest.raises(InvalidInputError, match="method"):
        poincare_analysis(gait.model, gait, method="newton")
    with pytest.raises(OutOfRangeError, match="sensitivity_step"):
        poincare_analysis(gait.model, gait, sensitivity_step=0.0)


def test_poincare_refuses_another_engine_and_bad_tolerances():
    gait = _gait8()  # each is refused before any step is integrated
    with pytest.raises(InvalidInputError, match=r"engine = 'mujoco'.*rigid hybrid model"):
        poincare_analysis(gait.model, gait, engine="mujoco")
    with pytest.raises(OutOfRangeError, match=r"atol = -1 is outside the allowed range \(0, 1\]"):
        poincare_analysis(gait.model, gait, atol=-1.0)


# -- exact sensitivities against finite differences ----------------------------------------
def _hybrid_map(mode: str, result, rtol: float):
    """P(z) by the hybrid loop itself, in the result's chart (re-implemented here: E_v = 0
    solved for the dropped angle by Newton's method on BipedModel.swing_foot)."""
    gait, law, options = _MODES[mode]()
    model = gait.model
    j = result.chart_index
    keep = [i for i in range(10) if i != j]
    law = law if law is not None else FeedforwardPD(gait)

    def to_x(z):
        x = np.empty(10)
        x[keep] = z
        x[j] = result.fixed_point[j]
        for _ in range(30):
            x[j] -= model.swing_foot(x[:5])[1] / model.swing_foot_jacobian(x[:5])[1, j]
        return x

    def P(z):
        x_minus = to_x(z)
        imp = model.impact(x_minus[:5], x_minus[5:])
        sim = simulate(
            model,
            gait,
            law,
            q0=imp.q,
            dq0=imp.dq,
            max_steps=1,
            duration=3 * gait.step_period,
            rtol=rtol,
            atol=rtol * 1e-2,
            **options,
        )
        assert sim.completed and len(sim.pre_impact_states) == 1
        return sim.pre_impact_states[0][keep]

    return P, result.fixed_point[keep]


@pytest.mark.parametrize("mode", ["default", "paper"])
def test_exact_poincare_jacobian_matches_central_differences_of_the_map(mode):
    """∂P/∂z from the sensitivities against central differences of the hybrid loop's own map
    along three directions (ε = 1e-4, rtol 1e-9). The map is C¹ but not C² (the torques kink
    at the knots), so the differences are only first-order accurate, and their rounding
    error is ≈ 1e-9 |z| / ε: they move by 1e-3–6e-3 between ε = 1e-4 and 3e-5 (measured),
    on |J v| ≈ 7–90; the exact J v is within 1.5e-3 of them at ε = 1e-4."""
    result = _exact(mode)
    assert result.method == "exact"
    assert result.sensitivity["controller_derivative"] == "analytic"
    P, z = _hybrid_map(mode, result, 1e-9)
    rng = np.random.default_rng(2)
    eps = 1e-4
    for v in rng.normal(size=(3, len(z))):
        v /= np.linalg.norm(v)
        fd = (P(z + eps * v) - P(z - eps * v)) / (2 * eps)
        np.testing.assert_allclose(result.jacobian @ v, fd, atol=1e-2)


@pytest.mark.parametrize("mode", ["default"])
def test_exact_and_finite_difference_methods_agree(mode):
    """The finite-difference method (its own Newton from a point 5e-6 off the exact fixed
    point, on the hybrid loop's map at rtol 1e-8, δ = 1e-3) finds the same fixed point to its
    tolerance (1e-5) and the same spectral radius to its own accuracy: its eigenvalues move
    by 5e-4 with the tolerances (see poincare_analysis), the exact ones by < 1e-5.

    δ = 1e-3, not 1e-4: the integrator's step-size choices make the differences' noise
    ~rtol/δ. With δ = 1e-4 the complex pair moved by 6e-3 when the impact map changed by
    1e-13 (a new implementation), against 7e-5 at rtol 1e-9 (ten times slower)."""
    exact = _exact(mode)
    gait, law, options = _MODES[mode]()
    x0 = exact.fixed_point + 5e-6 * np.r_[np.zeros(5), np.ones(5)]
    fd = poincare_analysis(
        gait.model,
        gait,
        law,
        x0=x0,
        method="fd",
        rtol=1e-8,
        atol=1e-10,
        delta=1e-3,
        **options,
    )
    assert fd.method == "fd" and fd.chart_index == exact.chart_index
    np.testing.assert_allclose(fd.fixed_point, exact.fixed_point, atol=1e-5)
    assert fd.spectral_radius == pytest.approx(exact.spectral_radius, abs=1e-3)
    assert fd.step_period == pytest.approx(exact.step_period, abs=1e-6)
    # the complex pair after it is 2e-3 off at δ = 1e-3 (the differences' truncation error);
    # the small eigenvalues of the differences are their noise
    np.testing.assert_allclose(fd.eigenvalues[:3], exact.eigenvalues[:3], atol=6e-3)
    assert exact.map_evaluations < fd.map_evaluations / 4


def test_saturated_torques_fall_back_to_finite_differences():
    """The clipped torque has kinks the variational equations do not follow: the analysis
    says so and differentiates the map instead (here the saturated loop does not walk: the
    swing foot scuffs, and the map fails as it would in the hybrid loop)."""
    gait = _gait8()
    lines: list[str] = []
    with pytest.raises(SolverError, match="scuffing"):
        poincare_analysis(
            gait.model,
            gait,
            x0=_exact("default").fixed_point,
            saturate=True,
            check_stance_force=False,
            rtol=1e-7,
            atol=1e-9,
            progress=lines.append,
        )
    assert any("finite differences: saturated torques" in line for line in lines)
