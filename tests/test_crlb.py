"""Tests for gyrograv.crlb: the bound against a numerical Fisher information and Monte Carlo."""

import numpy as np
import pytest

import gyrograv as gg
from gyrograv import crlb
from gyrograv.cofactor import cramer_inverse
from gyrograv.scenario import NOMINAL as S

W0 = S.omega0


def numerical_fisher(n, dt, omega, A, beta, xi, noise_sd, names, D=S.disturbance_D, tau=S.disturbance_tau):
    """Central differences of the signal itself: an independent route to J."""
    t = np.arange(n) * dt
    theta = {"R": 0.0, "Ac": A * np.cos(beta), "As": A * np.sin(beta), "omega": omega, "xi": xi, "D": D, "tau": tau}

    def signal(p):
        return (p["R"] + np.exp(-p["xi"] * t) * (p["Ac"] * np.sin(p["omega"] * t) + p["As"] * np.cos(p["omega"] * t))
                + p["D"] * np.exp(-t / p["tau"]))

    cols = []
    for name in names:
        h = 1e-6 * max(abs(theta[name]), 1e-3 if name != "xi" else 1e-6)
        up, down = dict(theta), dict(theta)
        up[name] += h
        down[name] -= h
        cols.append((signal(up) - signal(down)) / (2 * h))
    J = np.column_stack(cols)
    return J.T @ J / noise_sd**2


@pytest.mark.parametrize("case", list(crlb.CASES))
@pytest.mark.parametrize("periods, beta", [(1.0, 0.3), (2.7, 2.0), (3.0, 0.6)])
def test_fisher_information_against_finite_differences(case, periods, beta):
    n = S.n_samples(periods)
    kw = dict(A=S.amplitude, beta=beta, noise_sd=S.noise_sd, xi=S.damping, D=S.disturbance_D, tau=S.disturbance_tau)
    analytic = crlb.fisher_information(n, 1.0, W0, case=case, **kw)
    numeric = numerical_fisher(n, 1.0, W0, S.amplitude, beta, S.damping, S.noise_sd, crlb.CASES[case])
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6 * np.max(np.abs(analytic)))
    bound = crlb.cramer_rao_bound(n, 1.0, W0, case=case, **kw)
    assert bound == pytest.approx(np.linalg.inv(numeric)[0, 0], rel=1e-4)


def test_known_frequency_bound_is_the_lsq_variance():
    n = S.n_samples(3)
    bound = crlb.cramer_rao_bound(n, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd)
    assert bound == pytest.approx(S.noise_sd**2 * cramer_inverse(n, W0, dps=40)[0][0, 0], rel=1e-12)


def test_bounds_are_ordered():
    n = S.n_samples(2.3)
    b = [crlb.cramer_rao_bound(n, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd, xi=S.damping,
                               D=S.disturbance_D, tau=S.disturbance_tau, case=c) for c in crlb.CASES]
    assert b[0] <= b[1] <= b[2] <= b[3]


def test_lsq_is_efficient_on_the_exact_model():
    """MSE / CRLB within Monte Carlo error of 1 (2000 records: the ratio's s.d. is about 0.03)."""
    t = S.times(2.3)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, nonlinear=False)
    records = clean + np.random.default_rng(12).normal(0, S.noise_sd, size=(2000, t.size))
    mse = np.mean((gg.fit_lsq(records, 1.0, W0).R - S.R) ** 2)
    bound = crlb.cramer_rao_bound(t.size, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd)
    assert mse / bound == pytest.approx(1.0, abs=3 * np.sqrt(2 / 2000))


def test_ml_attains_the_unknown_frequency_bound():
    t = S.times(2.3)
    clean = gg.simulate(t, R=S.R, A=S.amplitude, beta=S.phase, omega0=W0, nonlinear=False)
    rng = np.random.default_rng(13)
    est = np.array([crlb.ml_estimate(clean + rng.normal(0, S.noise_sd, t.size), 1.0, W0 * (1 + 1e-3))[0] for _ in range(300)])
    bound = crlb.cramer_rao_bound(t.size, 1.0, W0, A=S.amplitude, beta=S.phase, noise_sd=S.noise_sd, case="frequency")
    assert np.mean((est - S.R) ** 2) / bound == pytest.approx(1.0, abs=3 * np.sqrt(2 / 300))


def test_bad_input():
    with pytest.raises(ValueError, match="case must be"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.02, beta=0.1, noise_sd=1e-5, case="everything")
    with pytest.raises(ValueError, match="singular"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.0, beta=0.1, noise_sd=1e-5, case="frequency")
    with pytest.raises(ValueError, match="finite disturbance time constant"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.02, beta=0.1, noise_sd=1e-5, case="frequency_damping_disturbance")
    with pytest.raises(ValueError, match="noise_sd must be > 0"):
        crlb.cramer_rao_bound(100, 1.0, W0, A=0.02, beta=0.1, noise_sd=0.0)
    with pytest.raises(ValueError, match="n must be >= 3"):
        crlb.fisher_information(2, 1.0, W0, A=0.02, beta=0.1, noise_sd=1e-5)


@pytest.mark.parametrize("tau", [S.disturbance_tau, np.inf])
def test_closed_form_gradient_is_sympys(tau):
    """model.signal_gradient (hand-written, so that a fit never imports sympy) equals the derivatives
    sympy takes of s itself, column by column, to rounding."""
    from gyrograv.model import SIGNAL_PARAMETERS, signal_gradient

    t = np.linspace(0.0, 1500.0, 301)
    p = dict(R=1e-4, Ac=3e-3, As=-2e-3, omega=W0 * 1.01, xi=2e-4, D=5e-4 if np.isfinite(tau) else 0.0, tau=tau)
    _, _, functions = crlb._symbolic()
    ours = signal_gradient(t, **p)
    assert tuple(ours) == SIGNAL_PARAMETERS
    for name in SIGNAL_PARAMETERS:
        theirs = np.broadcast_to(functions[name](t, *[p[k] if np.isfinite(p[k]) else 1.0 for k in SIGNAL_PARAMETERS]), t.shape)
        if not np.isfinite(tau) and name in ("D", "tau"):
            theirs = np.zeros_like(t)  # no disturbance: its columns are not used
        np.testing.assert_allclose(ours[name], theirs, rtol=1e-12, atol=1e-15 * np.max(np.abs(theirs), initial=1.0))


def test_closed_form_hessian_is_sympys():
    """model.signal_hessian: every second derivative of s, sympy's to rounding, and no nonzero pair left out."""
    import itertools

    import sympy as sp

    from gyrograv.model import SIGNAL_PARAMETERS, signal_hessian

    s, _, _ = crlb._symbolic()
    names = {"R": "R", "Ac": "A_c", "As": "A_s", "omega": "omega", "xi": "xi", "D": "D", "tau": "tau"}
    sym = {k: next(x for x in s.free_symbols if str(x) == v) for k, v in names.items()}
    tsym = next(x for x in s.free_symbols if str(x) == "t")
    t = np.linspace(0.0, 1500.0, 301)
    p = dict(R=1e-4, Ac=3e-3, As=-2e-3, omega=W0 * 1.01, xi=2e-4, D=5e-4, tau=S.disturbance_tau)
    ours = signal_hessian(t, **p)
    order = {name: i for i, name in enumerate(SIGNAL_PARAMETERS)}
    for a, b in itertools.combinations_with_replacement(SIGNAL_PARAMETERS, 2):
        expr = sp.diff(s, sym[a], sym[b])
        f = sp.lambdify((tsym, *[sym[k] for k in SIGNAL_PARAMETERS]), expr, "numpy")
        theirs = np.broadcast_to(f(t, *[p[k] for k in SIGNAL_PARAMETERS]), t.shape)
        key = (a, b) if order[a] <= order[b] else (b, a)
        if expr == 0:
            assert key not in ours
            continue
        np.testing.assert_allclose(ours[key], theirs, rtol=1e-12, atol=1e-15 * np.max(np.abs(theirs)))
