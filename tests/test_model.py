"""Tests for gyrograv.model: sampling, the simulated signal (1)-(3), its integration error, and the
one fitted signal with its closed-form derivatives."""

import math

import numpy as np
import pytest

import gyrograv as g
from gyrograv.model.motion import (CASES, case_name, damped_frequency, integrate_precession, signal,
                            signal_jacobian, symbolic_signal)
from gyrograv.model.scenario import NOMINAL as S

T0 = 360.0  # a precession period of minutes, as in instruments of this class
OMEGA0 = 2 * np.pi / T0
W0 = S.omega0


def test_sample_times_convention():
    t = g.sample_times(5, 0.5)
    np.testing.assert_array_equal(t, [0.0, 0.5, 1.0, 1.5, 2.0])


@pytest.mark.parametrize("n, dt", [(2, 1.0), (0, 1.0), (3.5, 1.0), (True, 1.0), (5, 0.0), (5, -1.0), (5, np.nan), (5, np.inf)])
def test_sample_times_rejects(n, dt):
    with pytest.raises(ValueError):
        g.sample_times(n, dt)


@pytest.mark.parametrize("A", [0.01, 0.05, 0.2])
@pytest.mark.parametrize("xi", [0.0, 1e-4, 1e-3])
def test_linear_integration_matches_solution_2(A, xi):
    """Independent route: the exact solution (2) of the linearised equation (1), over 20 periods."""
    t = g.sample_times(7201, 1.0)
    phi, _ = integrate_precession(t, A=A, beta=0.3, omega0=OMEGA0, xi=xi, nonlinear=False)
    omega = np.sqrt(OMEGA0**2 - xi**2)
    exact = A * np.exp(-xi * t) * np.sin(omega * t + 0.3)
    assert np.max(np.abs(phi - exact)) < 1e-10 * A


@pytest.mark.parametrize("A", [0.01, 0.05, 0.5, 2.0])
def test_nonlinear_integration_conserves_energy(A):
    """Independent route: phi'^2/2 + omega0^2 (1 - cos phi) is conserved when xi = 0."""
    t = g.sample_times(7201, 1.0)
    phi, dphi = integrate_precession(t, A=A, beta=1.1, omega0=OMEGA0, nonlinear=True)
    energy = 0.5 * dphi**2 + OMEGA0**2 * (1 - np.cos(phi))
    assert np.ptp(energy) < 1e-10 * energy[0]


def test_nonlinear_period_lengthens_with_amplitude():
    """The pendulum's period grows like T0 (1 + A^2/16): the nonlinearity is really in the signal."""
    A = 0.3
    t = np.linspace(0, 3 * T0, 30001)
    phi, _ = integrate_precession(t, A=A, beta=np.pi / 2, omega0=OMEGA0, nonlinear=True)
    # beta = pi/2 starts at the turning point phi = A with phi' = 0: find the next turning points.
    crossings = np.flatnonzero((phi[:-1] > 0) & (phi[1:] <= 0))
    frac = phi[crossings] / (phi[crossings] - phi[crossings + 1])
    times = t[crossings] + frac * (t[1] - t[0])
    period = np.mean(np.diff(times))
    # The exact pendulum period at amplitude A: T0 * 2 K(sin(A/2)) / pi.
    from scipy.special import ellipk

    exact = T0 * 2 * ellipk(np.sin(A / 2) ** 2) / np.pi
    assert period == pytest.approx(exact, rel=1e-7)
    assert period > T0 * (1 + A**2 / 16) * 0.999


def test_initial_conditions_are_those_of_solution_2():
    A, beta, xi = 0.05, 0.7, 1e-3
    phi, dphi = integrate_precession([0.0], A=A, beta=beta, omega0=OMEGA0, xi=xi)
    omega = damped_frequency(OMEGA0, xi)
    assert phi[0] == pytest.approx(A * np.sin(beta), rel=1e-15)
    assert dphi[0] == pytest.approx(A * (omega * np.cos(beta) - xi * np.sin(beta)), rel=1e-15)


def test_simulate_adds_offset_disturbance_and_seeded_noise():
    t = g.sample_times(500, 2.0)
    kw = dict(R=0.01, A=0.05, beta=0.4, omega0=OMEGA0, xi=1e-4)
    clean = g.simulate(t, **kw)
    phi, _ = integrate_precession(t, A=0.05, beta=0.4, omega0=OMEGA0, xi=1e-4)
    np.testing.assert_allclose(clean, 0.01 + phi, rtol=0, atol=1e-15)
    delta = g.exponential_disturbance(1e-3, 100.0)
    disturbed = g.simulate(t, **kw, disturbance=delta)
    np.testing.assert_allclose(disturbed - clean, 1e-3 * np.exp(-t / 100.0), rtol=0, atol=1e-15)
    a = g.simulate(t, **kw, noise_sd=1e-5, rng=np.random.default_rng(7))
    b = g.simulate(t, **kw, noise_sd=1e-5, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    noise = a - clean
    assert np.std(noise) == pytest.approx(1e-5, rel=0.1)


def test_simulate_zero_amplitude_is_constant():
    t = g.sample_times(10, 1.0)
    np.testing.assert_array_equal(g.simulate(t, R=0.2, A=0.0, beta=0.0, omega0=OMEGA0), np.full(10, 0.2))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(xi=OMEGA0), "xi must be < omega0"),
        (dict(xi=2 * OMEGA0), "xi must be < omega0"),
        (dict(xi=-1e-3), "xi must be >= 0"),
        (dict(omega0=0.0), "omega0 must be > 0"),
        (dict(omega0=-1.0), "omega0 must be > 0"),
        (dict(A=np.nan), "A must be finite"),
        (dict(R=np.inf), "R must be finite"),
        (dict(noise_sd=-1.0), "noise_sd must be >= 0"),
        (dict(noise_sd=1e-5), "needs rng"),
        (dict(noise_sd=1e-5, rng=42), "needs rng"),
        (dict(disturbance=3.0), "disturbance must be a callable"),
        (dict(disturbance=lambda t: np.full(3, 0.0)), "disturbance\\(t\\) must return shape"),
        (dict(disturbance=lambda t: np.full_like(t, np.nan)), "NaN"),
    ],
)
def test_simulate_rejects_bad_parameters(kwargs, message):
    base = dict(R=0.0, A=0.05, beta=0.0, omega0=OMEGA0)
    base.update(kwargs)
    with pytest.raises(ValueError, match=message):
        g.simulate(g.sample_times(10, 1.0), **base)


@pytest.mark.parametrize(
    "t, message",
    [([], "non-empty"), ([[0.0, 1.0]], "1-D"), ([0.0, np.nan], "finite"), ([-1.0, 0.0], "start at or after 0"),
     ([0.0, 2.0, 1.0], "strictly increasing"), ([0.0, 1.0, 1.0], "strictly increasing"), (["a", "b"], "real times")],
)
def test_simulate_rejects_bad_times(t, message):
    with pytest.raises(ValueError, match=message):
        g.simulate(t, R=0.0, A=0.05, beta=0.0, omega0=OMEGA0)


def test_exponential_disturbance_validates():
    with pytest.raises(ValueError, match="tau must be > 0"):
        g.exponential_disturbance(1.0, 0.0)
    with pytest.raises(ValueError, match="D must be finite"):
        g.exponential_disturbance(np.nan, 1.0)


# --- the fitted signal and its derivatives ------------------------------------------------------

@pytest.mark.parametrize("tau", [S.disturbance_tau, np.inf])
def test_closed_form_gradient_is_sympys(tau):
    """model.signal_gradient (hand-written, so that a fit never imports sympy) equals the derivatives
    sympy takes of s itself, column by column, to rounding."""
    from gyrograv.model.motion import SIGNAL_PARAMETERS, signal_gradient

    t = np.linspace(0.0, 1500.0, 301)
    p = dict(R=1e-4, Ac=3e-3, As=-2e-3, omega=W0 * 1.01, xi=2e-4, D=5e-4 if np.isfinite(tau) else 0.0, tau=tau)
    _, _, functions = symbolic_signal()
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

    from gyrograv.model.motion import SIGNAL_PARAMETERS, signal_hessian

    s, _, _ = symbolic_signal()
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


def test_signal_is_the_model_and_its_batch_gives_one_curve_per_record():
    t = np.linspace(0.0, 1000.0, 51)
    one = signal(t, 1e-4, 3e-3, -2e-3, W0, 2e-5, 5e-4, 300.0)
    by_hand = 1e-4 + np.exp(-2e-5 * t) * (3e-3 * np.sin(W0 * t) - 2e-3 * np.cos(W0 * t)) + 5e-4 * np.exp(-t / 300.0)
    np.testing.assert_allclose(one, by_hand, rtol=1e-15, atol=1e-18)
    assert np.array_equal(signal(t, 1e-4, 3e-3, -2e-3, W0, 2e-5, 0.0, 300.0), signal(t, 1e-4, 3e-3, -2e-3, W0, 2e-5))
    assert np.array_equal(signal(t, 1e-4, 3e-3, -2e-3, W0, 2e-5, 5e-4, math.inf), signal(t, 1e-4, 3e-3, -2e-3, W0, 2e-5))
    batch = signal(t, np.array([1e-4, 2e-4]), np.array([3e-3, 1e-3]), -2e-3, W0, 2e-5, np.array([5e-4, 0.0]),
                   np.array([300.0, math.inf]))
    assert batch.shape == (2, t.size)
    np.testing.assert_allclose(batch[0], one, rtol=1e-15, atol=1e-18)
    np.testing.assert_allclose(batch[1], signal(t, 2e-4, 1e-3, -2e-3, W0, 2e-5), rtol=1e-15, atol=1e-18)


def test_jacobian_columns_follow_the_cases():
    t = np.linspace(0.0, 1000.0, 51)
    kw = dict(R=0.0, A=0.02, beta=0.6, omega=W0, xi=2e-5, D=5e-4, tau=300.0)
    for case, names in CASES.items():
        assert names[0] == "R" and signal_jacobian(t, case=case, **kw).shape == (t.size, len(names))
    for case in CASES:
        assert case_name(case) == case
    for name in ("everything", "frequency", None):   # "frequency" once meant the frequency unknown: no longer a name
        with pytest.raises(ValueError, match="case must be one of"):
            case_name(name)


def test_joint_signal_is_the_signal_with_the_drift_and_its_jacobian_signal_jacobians_columns():
    """Without the harmonic and the chirp the joint fit's signal is :func:`signal` plus r t, and its Jacobian's
    columns are :func:`signal_jacobian`'s to the bit (the fit's covariance and the noise criteria take them)."""
    from gyrograv.model.motion import joint_signal, joint_signal_jacobian

    t = np.linspace(0.0, 1000.0, 51)
    A, beta = 0.02, 0.6
    Ac, As = A * math.cos(beta), A * math.sin(beta)
    assert np.array_equal(joint_signal(t, 1e-4, A, beta, W0, 2e-5, 5e-4, 300.0, r=3e-9),
                          signal(t, 1e-4, Ac, As, W0, 2e-5, 5e-4, 300.0) + 3e-9 * t)
    for case, names in CASES.items():
        curve, J = joint_signal_jacobian(t, (*names, "r"), 1e-4, A, beta, W0, 2e-5, 5e-4, 300.0, r=3e-9)
        assert np.array_equal(curve, joint_signal(t, 1e-4, A, beta, W0, 2e-5, 5e-4, 300.0, r=3e-9))
        assert np.array_equal(J[:, :-1], signal_jacobian(t, R=1e-4, A=A, beta=beta, omega=W0, xi=2e-5, D=5e-4, tau=300.0,
                                                         case=case))
        assert np.array_equal(J[:, -1], t)


def test_joint_signal_jacobian_is_the_derivative_of_the_joint_signal():
    """With the third harmonic, the chirp, the drift (to the cubic) and the transient: every column is the central difference
    of :func:`joint_signal` by its parameter (the chirp's delta(t) held fixed, as the fit treats it), to the
    difference's own error (step h = 1e-5 of the parameter: truncation h^2 ~ 1e-10, rounding ~1e-11 of the
    signal over h)."""
    from gyrograv.model.motion import JOINT_PARAMETERS, joint_signal, joint_signal_jacobian

    t = np.linspace(0.0, 1500.0, 61)
    x = {"R": 1e-4, "Ac": 0.15, "As": -0.08, "omega": W0, "xi": 4e-5, "D": 5e-4, "tau": 300.0, "r": 2e-9,
         "r2": 3e-12, "r3": -2e-15, "H3s": 3e-5, "H3c": -1e-5}
    chirp = (-W0 * 0.17**2 / 16, 4e-5)

    def curve(p):
        return joint_signal(t, p["R"], math.hypot(p["Ac"], p["As"]), math.atan2(p["As"], p["Ac"]), p["omega"], p["xi"],
                            p["D"], p["tau"], r=p["r"], r2=p["r2"], r3=p["r3"], h3=(p["H3s"], p["H3c"]),
                            chirp=chirp)

    value, J = joint_signal_jacobian(t, JOINT_PARAMETERS, x["R"], math.hypot(x["Ac"], x["As"]),
                                     math.atan2(x["As"], x["Ac"]), x["omega"], x["xi"], x["D"], x["tau"], r=x["r"],
                                     r2=x["r2"], r3=x["r3"], h3=(x["H3s"], x["H3c"]), chirp=chirp)
    np.testing.assert_allclose(value, curve(x), rtol=0, atol=1e-17)
    for k, name in enumerate(JOINT_PARAMETERS):
        h = 1e-5 * abs(x[name])
        up, down = dict(x, **{name: x[name] + h}), dict(x, **{name: x[name] - h})
        numeric = (curve(up) - curve(down)) / (2 * h)
        np.testing.assert_allclose(J[:, k], numeric, rtol=1e-6, atol=1e-6 * np.max(np.abs(numeric)), err_msg=name)
