"""Tests for gyrograv.symbolic: each derivation, and each symbolic result against the library."""

import mpmath
import numpy as np
import pytest
import sympy as sp

import gyrograv as g
from gyrograv.model import symbolic as S
from gyrograv.estimators.cofactor import cramer_inverse, paper_R_coefficients

s = S.symbols()


def test_is_identity_can_say_no():
    """The identity test is not vacuous: near misses are rejected."""
    assert S.is_identity(sp.sin(s.gamma) ** 2 + sp.cos(s.gamma) ** 2, 1)
    assert not S.is_identity(sp.sin(s.gamma) ** 2 + sp.cos(s.gamma) ** 2, 1 + sp.sin(s.gamma) ** 3)
    assert S.is_identity(sp.sin(s.n * s.gamma), 2 * sp.sin(s.n * s.gamma / 2) * sp.cos(s.n * s.gamma / 2))
    assert not S.is_identity(sp.sin(s.n * s.gamma), 2 * sp.sin(s.n * s.gamma / 2) * sp.cos((s.n - 1) * s.gamma / 2))


def test_linear_model_4_from_2():
    _, _, coeffs, ok = S.linear_model()
    assert ok
    assert sp.simplify(coeffs[s.Ac] - s.A * sp.cos(s.beta)) == 0
    assert sp.simplify(coeffs[s.As] - s.A * sp.sin(s.beta)) == 0


def test_solution_2_solves_linearised_1_with_simulate_initial_conditions():
    residual, phi0, dphi0 = S.small_oscillation_check()
    assert residual == 0
    assert sp.simplify(phi0 - s.A * sp.sin(s.beta)) == 0
    omega = sp.sqrt(s.omega0**2 - s.xi**2)
    assert sp.simplify(dphi0 - s.A * (omega * sp.cos(s.beta) - s.xi * sp.sin(s.beta))) == 0


def test_normal_equations_have_the_papers_matrix():
    _, gradient, c, z = S.normal_equations()
    theta = s.gamma * (s.i - 1)
    expected = sp.Matrix([[1, sp.sin(theta), sp.cos(theta)],
                          [sp.sin(theta), sp.sin(theta) ** 2, sp.sin(theta) * sp.cos(theta)],
                          [sp.cos(theta), sp.sin(theta) * sp.cos(theta), sp.cos(theta) ** 2]])
    for a in range(3):
        for b in range(3):
            assert sp.simplify(c[a, b].function - expected[a, b]) == 0
    assert sp.simplify(z[1].function - s.psi[s.i] * sp.sin(theta)) == 0
    # the gradient is 2 (c x - z), summand by summand
    x = [s.R, s.Ac, s.As]
    for a in range(3):
        rebuilt = 2 * (sum(c[a, b].function * x[b] for b in range(3)) - z[a].function)
        assert sp.expand(gradient[a].function - rebuilt) == 0


def test_normal_equations_numerically_against_fit_lsq():
    """Lambdify c and z of (6) for a concrete record and solve: same as fit_lsq."""
    _, _, c, z = S.normal_equations()
    n, gamma = 9, 0.4
    rng = np.random.default_rng(3)
    psi = rng.normal(size=n)
    values = {s.gamma: gamma, s.n: n}
    def explicit(e):
        return float(sum(e.function.subs({**values, s.i: i}).subs(s.psi[i], psi[i - 1]) for i in range(1, n + 1)))
    C = np.array([[explicit(c[a, b]) for b in range(3)] for a in range(3)])
    Z = np.array([explicit(z[a]) for a in range(3)])
    x = np.linalg.solve(C, Z)
    est = g.fit_lsq(psi, 1.0, gamma)
    np.testing.assert_allclose(x, [est.R, est.Ac, est.As], rtol=1e-10)


def test_gram_determinant_n3_and_its_zeros():
    M, D, zeros = S.gram_determinant_n3()
    a = sp.Symbol("alpha", real=True)
    assert S.is_identity(D.subs(a, s.gamma), -4 * sp.sin(s.gamma) * sp.sin(s.gamma / 2) ** 2)
    assert zeros == sp.FiniteSet(0, sp.pi)
    # the reconstructed second condition (7), alpha != pi/2 + 2k pi, is not a zero:
    assert D.subs(a, sp.pi / 2) == -2


def test_geometric_sum_and_closed_forms_8():
    _, _, ok = S.geometric_sum()
    assert ok
    assert S.verify_closed_form_sums(range(1, 9))


def test_symbolic_sums_match_library_closed_forms():
    forms = S.closed_form_sums()
    f = {key: sp.lambdify((s.n, s.gamma), expr, "mpmath") for key, expr in forms.items()}
    from gyrograv.estimators.cofactor import closed_form_sums

    for n, gamma in [(3, 0.7), (50, 0.05), (1001, 2.2)]:
        lib = closed_form_sums(n, gamma, dps=30)
        with mpmath.workdps(30):
            for key in forms:
                assert abs(f[key](n, mpmath.mpf(gamma)) - lib[key]) < 1e-20 * max(1.0, abs(lib[key]))


def test_determinant_factorisation_and_solvability():
    factored, ok = S.closed_form_determinant()
    assert ok
    det = sp.lambdify((s.n, s.gamma), factored, "mpmath")
    for n in (3, 4, 10):
        for gamma in (0.3, 1.0, np.pi / 2, 2.9):
            assert det(n, gamma) > 0 and g.is_solvable(n, gamma)


def test_paper_R_form_is_cramer_and_matches_library():
    forms, ok = S.paper_R_form()
    assert ok
    lam = {k: sp.lambdify((s.n, s.gamma), v, "mpmath") for k, v in forms.items()}
    for n, gamma in [(3, 1.1), (40, 0.2), (999, 0.013)]:
        k1, k2, k3, K = paper_R_coefficients(n, gamma, dps=40)
        with mpmath.workdps(40):
            for name, lib in zip(("k1", "k2", "k3", "K"), (k1, k2, k3, K)):
                assert abs(lam[name](n, mpmath.mpf(gamma)) - lib) <= 1e-30 * abs(lib)
        M, _ = cramer_inverse(n, gamma, dps=40)
        np.testing.assert_allclose([float(k1 / K), float(k2 / K), float(k3 / K)], M[0], rtol=1e-13)


@pytest.mark.parametrize("Ac, As", [(0.03, 0.04), (-0.03, 0.04), (-0.03, -0.04), (0.03, -0.04), (0.0, 0.05)])
def test_amplitude_phase_rule_matches_library(Ac, As):
    A, beta = S.amplitude_phase_rule()
    from gyrograv.estimators.lsq import amplitude_phase

    amp, phase = amplitude_phase(Ac, As)
    exact = {s.Ac: sp.Rational(Ac), s.As: sp.Rational(As)}  # the doubles, exactly
    assert float(A.subs(exact).evalf(30)) == pytest.approx(amp, rel=1e-15)
    assert float(beta.subs(exact).evalf(30)) == pytest.approx(phase, rel=1e-15)


def test_determinant_factors():
    """The two factors of det c, their readings as centred sums, and which vanishes at k pi (chapter 1's text)."""
    f = S.determinant_factors(ns=(3, 4, 5, 6))
    assert f["product_ok"] and f["readings_ok"]
    assert f["limits"] == {(3, 0): (0, 0), (3, sp.pi): (0, 16), (4, 0): (0, 0), (4, sp.pi): (2, 0),
                           (5, 0): (0, 0), (5, sp.pi): (0, 48), (6, 0): (0, 0), (6, sp.pi): (3, 0)}


def test_determinant_factor_limits_by_chebyshev_equal_sympys_limits():
    """The limits come from the factors' Chebyshev forms (continuous in gamma) evaluated at k pi; sympy's own
    limit of the 0/0 quotients agrees (three of the four at n = 4; the fourth takes sympy seconds)."""
    f = S.determinant_factors(ns=(4,))
    first = f["first"].subs(s.n, 4)
    second = f["second"].subs(s.n, 4)
    assert sp.limit(first, s.gamma, 0) == f["limits"][(4, 0)][0]
    assert sp.limit(first, s.gamma, sp.pi) == f["limits"][(4, sp.pi)][0]
    assert sp.limit(second, s.gamma, sp.pi) == f["limits"][(4, sp.pi)][1]
    assert not S._dirichlet_polynomials(f["second"], 5).has(sp.sin)


def test_is_identity_handles_tan_sec_and_exp():
    g, n = s.gamma, s.n
    assert S.is_identity(sp.tan(g) * sp.cos(g), sp.sin(g))
    assert S.is_identity(sp.sec(n * g) ** 2 - sp.tan(n * g) ** 2, 1)
    assert S.is_identity(sp.exp(sp.I * n * g), sp.cos(n * g) + sp.I * sp.sin(n * g))
    assert not S.is_identity(sp.exp(sp.I * g), sp.cos(g) - sp.I * sp.sin(g))
    with pytest.raises(ValueError, match="integer combination"):
        S.is_identity(sp.exp(g), 1)   # a real exponent is not an angle of this problem
