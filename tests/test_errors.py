"""Tests for gyrograv.errors: the five first-order error terms (the paper's lost (11)-(13))."""

import math

import numpy as np
import pytest

import gyrograv as gg
from gyrograv.estimators import errors as E
from gyrograv.model import pendulum as P
from gyrograv.model import symbolic as S
from gyrograv.model.scenario import NOMINAL

W0 = NOMINAL.omega0
FULL = dict(A=0.03, beta=0.7, xi=2e-5, d_omega=1e-3 * W0, D=5e-5, tau=200.0)


def test_closed_form_sums_of_the_error_analysis():
    assert S.power_sums()[2]
    assert S.verify_error_sums((3, 4, 7))


def test_expansion_9_has_the_papers_terms():
    _, terms = S.first_order_perturbations()
    s, e = S.symbols(), S.error_symbols()
    import sympy as sp

    theta = s.gamma * s.k + s.beta
    assert sp.simplify(terms["nonlinearity"] - s.A**3 / 192 * sp.sin(3 * theta)) == 0
    assert sp.simplify(terms["damping"] + s.xi * s.k * e["dt"] * s.A * sp.sin(theta)) == 0
    assert sp.simplify(terms["nonisochronism"] + s.gamma * s.A**2 / 16 * s.k * s.A * sp.cos(theta)) == 0
    assert sp.simplify(terms["frequency_mismatch"] - e["d_omega"] * s.k * e["dt"] * s.A * sp.cos(theta)) == 0


def cases(count, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        n = int(np.round(np.exp(rng.uniform(np.log(3), np.log(2e4)))))
        gamma = float(np.exp(rng.uniform(np.log(1e-3), np.log(3.0))))
        if (n - 1) * gamma >= 2 * np.pi / 10:
            out.append((n, gamma, float(rng.uniform(-np.pi, np.pi))))
    return out


@pytest.mark.parametrize("n, gamma, beta", cases(40, seed=31))
def test_closed_form_agrees_with_direct_projection(n, gamma, beta):
    dt = 1.0
    params = dict(FULL, beta=beta, tau=float(20 * dt / gamma))
    closed = E.error_states(n, dt, gamma / dt, **params)
    projected = E.projected_error_states(n, dt, gamma / dt, **params)
    for name in E.SOURCES:
        scale = np.max(np.abs(projected[name]))
        assert np.max(np.abs(closed[name] - projected[name])) <= 1e-10 * scale, name


def test_error_terms_keys_and_types():
    terms = E.error_terms(1261, 1.0, W0, **FULL)
    assert list(terms) == ["nonlinearity", "damping", "nonisochronism", "frequency_mismatch", "disturbance"]
    assert all(isinstance(x, float) for x in terms.values())


def test_zero_sources_give_zero_errors_and_constant_disturbance_is_absorbed():
    terms = E.error_terms(500, 1.0, W0, A=0.0, beta=0.3)
    assert all(x == 0.0 for x in terms.values())
    terms = E.error_terms(500, 1.0, W0, A=0.02, beta=0.3, D=1e-4)  # tau = inf: a constant offset
    assert terms["disturbance"] == 1e-4


def test_disturbance_term_is_exact_against_simulation():
    """The signal is linear in D, so first order is exact: the simulated error equals the term."""
    t = NOMINAL.times()
    n = len(t)
    kw = dict(R=0.0, A=NOMINAL.amplitude, beta=0.6, omega0=W0, nonlinear=False)
    clean = gg.fit_lsq(gg.simulate(t, **kw), 1.0, W0).R
    disturbed = gg.fit_lsq(gg.simulate(t, **kw, disturbance=gg.exponential_disturbance(1e-4, 150.0)), 1.0, W0).R
    term = E.error_terms(n, 1.0, W0, A=NOMINAL.amplitude, beta=0.6, D=1e-4, tau=150.0)["disturbance"]
    assert disturbed - clean == pytest.approx(term, rel=1e-9)


@pytest.mark.parametrize("xi", [1e-6, 1e-5])
def test_damping_term_against_simulation(xi):
    """Ratio -> 1 with the second-order residual: |sim - analytic| / |analytic| ~ xi T_C."""
    t = NOMINAL.times()
    omega = math.sqrt(W0**2 - xi**2)
    sim = gg.fit_lsq(gg.simulate(t, R=0.0, A=0.03, beta=0.6, omega0=W0, xi=xi, nonlinear=False), 1.0, omega).R
    term = E.error_terms(len(t), 1.0, omega, A=0.03, beta=0.6, xi=xi)["damping"]
    assert abs(sim - term) <= 2 * xi * t[-1] * abs(term)


@pytest.mark.parametrize("rel", [1e-4, 1e-3])
def test_frequency_mismatch_term_against_simulation(rel):
    t = NOMINAL.times()
    d = rel * W0
    sim = gg.fit_lsq(gg.simulate(t, R=0.0, A=0.03, beta=0.6, omega0=W0, nonlinear=False), 1.0, W0 - d).R
    term = E.error_terms(len(t), 1.0, W0 - d, A=0.03, beta=0.6, d_omega=d)["frequency_mismatch"]
    assert abs(sim - term) <= 2 * d * t[-1] * abs(term)


def test_nonlinear_terms_against_simulation():
    """Nonlinear pendulum fitted at omega0: third harmonic + non-isochronism, to O(A^5)."""
    A = 0.05
    t = NOMINAL.times()
    A0, b0 = P.match_initial_conditions(A, 0.6, W0)
    sim = gg.fit_lsq(gg.simulate(t, R=0.0, A=A, beta=0.6, omega0=W0, nonlinear=True), 1.0, W0).R
    terms = E.error_terms(len(t), 1.0, W0, A=A0, beta=b0)
    predicted = terms["nonlinearity"] + terms["nonisochronism"]
    assert abs(sim - predicted) <= 0.01 * abs(predicted)


def test_error_state_map_equals_the_closed_forms():
    # the map uses three closed-form evaluations and the (A, beta) structure of the perturbations;
    # error_states evaluates the closed forms at each (A, beta) directly: they must agree to rounding
    rng = np.random.default_rng(11)
    told = dict(xi=3e-5, d_omega=-2e-6, D=1e-4, tau=170.0)
    for n, A, beta in zip(rng.integers(200, 3000, 6), rng.uniform(0.0, 0.1, 6), rng.uniform(-4.0, 7.0, 6)):
        state_map = E.error_state_map(int(n), 1.0, W0, **told)
        direct = E.error_states(int(n), 1.0, W0, A=A, beta=beta, **told)
        mapped = state_map(A, beta)
        for k in E.SOURCES:
            assert mapped[k] == pytest.approx(direct[k], rel=1e-12, abs=1e-14 * np.max(np.abs(direct[k])) + 1e-300)
    many = state_map(np.full(4, A), np.linspace(0, 3, 4))
    assert many["damping"].shape == (4, 3)
    with pytest.raises(ValueError, match="A must be finite"):
        state_map(-1.0, 0.0)
    with pytest.raises(ValueError):
        state_map.at_beta_0["damping"][0] = 1.0  # the memoised map is immutable
    # what the two derived parts hold: the coefficients of As (linear sources) and of sin 3 beta (nonlinearity)
    assert set(state_map.per_unit_As) == {"damping", "nonisochronism", "frequency_mismatch"}
    assert set(state_map.per_unit_sin3beta) == {"nonlinearity"}
    at_90 = E.error_states(state_map.n, 1.0, W0, A=1.0, beta=math.pi / 2, **told)
    for k in state_map.per_unit_As:
        assert state_map.per_unit_As[k] == pytest.approx(at_90[k], rel=1e-12, abs=1e-14 * np.max(np.abs(at_90[k])))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(n=2), "n must be >= 3"),
        (dict(n=10.5), "n must be an integer"),
        (dict(dt=0.0), "dt must be > 0"),
        (dict(omega=-1.0), "omega must be > 0"),
        (dict(omega=math.pi), "singular"),
        (dict(A=-0.1), "A must be >= 0"),
        (dict(A=math.nan), "A must be finite"),
        (dict(beta=math.inf), "beta must be finite"),
        (dict(xi=-1e-5), "xi must be >= 0"),
        (dict(d_omega=math.nan), "d_omega must be finite"),
        (dict(D=math.inf), "D must be finite"),
        (dict(tau=0.0), "tau must be a time constant"),
        (dict(tau=math.nan), "tau must be a time constant"),
        (dict(tau="long"), "tau must be a time constant"),
    ],
)
def test_error_terms_rejects_bad_input(kwargs, message):
    base = dict(n=100, dt=1.0, omega=0.05, A=0.03, beta=0.5)
    base.update(kwargs)
    n, dt, omega = base.pop("n"), base.pop("dt"), base.pop("omega")
    with pytest.raises(ValueError, match=message):
        E.error_terms(n, dt, omega, **base)


# --- record length against the sizes of damping and mismatch -------------------------------


def test_summed_error_is_the_sum_of_the_closed_forms():
    s = NOMINAL
    for periods in (1.5, 3.0):
        terms = E.error_terms(s.n_samples(periods), s.sampling_step, s.omega_used, A=s.amplitude, beta=s.phase,
                              xi=s.damping, d_omega=s.frequency_mismatch, D=s.disturbance_D, tau=s.disturbance_tau)
        assert E.summed_error(s, periods) == pytest.approx(sum(terms.values()), rel=1e-9)


def test_whole_period_error_against_the_closed_forms():
    """At whole periods the damping + mismatch error, worst over beta, is (A/omega) sqrt(xi^2 + d_omega^2)."""
    s = NOMINAL
    betas = np.linspace(0.0, np.pi, 721)
    expected = E.whole_period_error(s.amplitude, s.omega_used, s.damping, s.frequency_mismatch)
    for periods in (1, 2, 3, 5):
        states = E.error_state_map(s.n_samples(periods), s.sampling_step, s.omega_used, xi=s.damping,
                                   d_omega=s.frequency_mismatch)(s.amplitude, betas)
        worst = np.max(np.abs(states["damping"][:, 0] + states["frequency_mismatch"][:, 0]))
        assert worst == pytest.approx(expected, rel=0.02)   # sampled, and periods of omega0, not of omega_used
    assert E.whole_period_error(0.02, 0.01, 3e-5, -4e-5) == pytest.approx(0.02 / 0.01 * 5e-5)
    with pytest.raises(ValueError, match="omega must be > 0"):
        E.whole_period_error(0.02, 0.0, 1e-5)


def test_scaling_damping_and_mismatch():
    s = E.with_damping_and_mismatch_scaled(NOMINAL, 0.5)
    assert s.damping == 0.5 * NOMINAL.damping and s.frequency_mismatch == 0.5 * NOMINAL.frequency_mismatch
    assert s.disturbance_D == NOMINAL.disturbance_D and s.amplitude == NOMINAL.amplitude
    assert E.with_damping_and_mismatch_scaled(NOMINAL, 0.0).omega_used == NOMINAL.omega0   # the frequency known
    with pytest.raises(ValueError, match="scale must be >= 0"):
        E.with_damping_and_mismatch_scaled(NOMINAL, -1.0)


def test_crossing_scale_is_where_the_two_lengths_change_places():
    s = NOMINAL
    crossing = E.crossing_scale(s, 3.0, 2.5)
    assert 0.0 < crossing < 1.0
    at = E.with_damping_and_mismatch_scaled(s, crossing)
    closed = [abs(sum(E.error_terms(at.n_samples(P), at.sampling_step, at.omega_used, A=at.amplitude, beta=at.phase,
                                    xi=at.damping, d_omega=at.frequency_mismatch, D=at.disturbance_D,
                                    tau=at.disturbance_tau).values())) for P in (3.0, 2.5)]
    assert closed[0] == pytest.approx(closed[1], rel=1e-8)   # equal by the closed forms too
    for scale, longer_wins in ((0.9 * crossing, True), (1.1 * crossing, False)):
        scaled = E.with_damping_and_mismatch_scaled(s, scale)
        assert (abs(E.summed_error(scaled, 3.0)) < abs(E.summed_error(scaled, 2.5))) == longer_wins
    with pytest.raises(ValueError, match="must beat"):
        E.crossing_scale(s, 3.5, 3.0)   # 3.5 periods beats 3 at every scale: no crossing


# --- reproducers of the long fuzz profile (tests/test_fuzz.py, GYROGRAV_FUZZ=long) ----------------

@pytest.mark.filterwarnings("error")
def test_a_frequency_mismatch_as_large_as_the_frequency_is_refused():
    """d_omega = 1.8e308 (the fuzz's draw) made the multiple-precision terms inf, and their convergence
    test NaN (a RuntimeWarning): d_omega must be below the told frequency in magnitude, and is refused
    naming d_omega; just inside the bound the terms are finite."""
    w = 2 * np.pi / 420.0
    base = dict(A=0.02, beta=0.6, xi=2e-5)
    for d_omega in (1.7976931348623157e308, w, -w, 3.0):
        with pytest.raises(ValueError, match=r"d_omega must be a frequency mismatch smaller than the told frequency"):
            E.error_terms(60, 20.0, w, d_omega=d_omega, **base)
    for d_omega in (0.999 * w, -0.999 * w):
        assert all(np.isfinite(list(E.error_terms(60, 20.0, w, d_omega=d_omega, **base).values())))


@pytest.mark.filterwarnings("error")
def test_a_disturbance_beyond_the_angle_bound_is_refused_by_the_error_terms():
    """The error terms share the bound on D, 1e100 rad, with the Cramer-Rao bound."""
    with pytest.raises(ValueError, match=r"D must be an angle in radians, \|D\| <= 1e\+100"):
        E.error_terms(60, 20.0, 2 * np.pi / 420.0, A=0.02, beta=0.6, D=1.7976931348623157e308, tau=100.0)
    assert np.isfinite(E.error_terms(60, 20.0, 2 * np.pi / 420.0, A=0.02, beta=0.6, D=1e100, tau=100.0)["disturbance"])


def test_projected_error_states_of_some_sources_are_those_of_all():
    projected_error_states = E.projected_error_states
    """A sweep over one source (chapter 3's disturbance over 4,656 record lengths) fits only it: the
    same perturbation fitted by the same operator, so the same arrays to the bit."""
    kwargs = dict(A=0.02, beta=np.array([0.1, 0.6]), xi=1e-4, d_omega=1e-4, D=1e-5, tau=50.0)
    every = projected_error_states(301, 1.0, 2 * np.pi / 100, **kwargs)
    some = projected_error_states(301, 1.0, 2 * np.pi / 100, sources=("disturbance", "damping"), **kwargs)
    assert sorted(some) == ["damping", "disturbance"]
    assert all(np.array_equal(some[name], every[name]) for name in some)
    assert list(projected_error_states(301, 1.0, 2 * np.pi / 100, sources="damping", **kwargs)) == ["damping"]
    for bad in ("hail", (), ("damping", "hail")):
        with pytest.raises(ValueError, match="sources must be names of"):
            projected_error_states(301, 1.0, 2 * np.pi / 100, sources=bad, **kwargs)


def test_disturbance_error_states_equal_projected_error_states_one_at_a_time():
    """The sweep of chapter 3 (every record length, six taus, one fit per length) is the projection of
    projected_error_states(..., sources=("disturbance",)) taken one (n, tau) at a time. Both apply the same
    memoised LSQ weights W to the same samples D exp(-t/tau): as a batch and as one record the products may
    sum in other orders, and numpy's exp may take another kernel for a column of taus (a few ulps), so each
    component differs by at most (2 gamma_n + 8 eps) sum_i |W_ji| |e_i| (gamma_n = n eps / (1 - n eps))."""
    from gyrograv.estimators.lsq import lsq_operator

    errors = E
    dt, omega, D = 1.0, 2 * np.pi / 420, 10 * gg.ARCSEC
    ns = [105, 106, 420, 421, 1260, 3361]
    taus = np.array([0.05, 0.5, 2.0]) * 420
    sweep = errors.disturbance_error_states(ns, dt, omega, D=D, taus=taus)
    assert sweep.shape == (taus.size, len(ns), 3)
    eps = np.finfo(float).eps
    for i, n in enumerate(ns):
        W = lsq_operator(n, dt, omega).weights[:3]
        for j, tau in enumerate(taus):
            one = errors.projected_error_states(n, dt, omega, A=0.02, beta=0.6, D=D, tau=float(tau),
                                                sources=("disturbance",))["disturbance"]
            e = D * np.exp(-np.arange(n) * dt / tau)
            bound = (2 * n * eps / (1 - n * eps) + 8 * eps) * (np.abs(W) @ np.abs(e))
            assert np.all(np.abs(sweep[j, i] - one) <= bound)


def test_disturbance_error_states_validates():
    from gyrograv.estimators.lsq import lsq_operator

    errors = E
    with pytest.raises(ValueError, match="taus"):
        errors.disturbance_error_states([100], 1.0, 0.01, D=1e-5, taus=[-1.0])
    with pytest.raises(ValueError, match="taus"):
        errors.disturbance_error_states([100], 1.0, 0.01, D=1e-5, taus=[])
    with pytest.raises(ValueError, match="n"):
        errors.disturbance_error_states([2], 1.0, 0.01, D=1e-5, taus=[10.0])
    # no decay: the constant D, as projected_error_states projects it (the bound of the test above); R absorbs it,
    # W 1 = e_1 up to the rounding of the QR, about kappa(H) n eps, far below 1e-12 for this H of 2.4 periods
    W = lsq_operator(300, 1.0, 0.05).weights[:3]
    one = errors.projected_error_states(300, 1.0, 0.05, A=0.0, beta=0.0, D=1e-5, tau=math.inf, sources="disturbance")
    bound = (2 * 300 * np.finfo(float).eps / (1 - 300 * np.finfo(float).eps)) * np.abs(W).sum(axis=1) * 1e-5
    got = errors.disturbance_error_states([300], 1.0, 0.05, D=1e-5, taus=[np.inf])[0, 0]
    assert np.all(np.abs(got - one["disturbance"]) <= bound) and abs(got[0] - 1e-5) < 1e-12 * 1e-5


def test_projected_error_states_by_length_is_projected_error_states_per_length():
    """One sampling on the longest record, each length fitted on its first samples: equal to the last bit to
    projected_error_states at every length, for an array of phases and one source or all; bad lengths refused."""
    from gyrograv.estimators.errors import projected_error_states, projected_error_states_by_length

    w, betas = 2 * np.pi / 100, np.linspace(0.0, np.pi, 5)
    lengths = [130, 301, 251]
    by_n = projected_error_states_by_length(lengths, 1.0, w, A=0.02, beta=betas, xi=1e-4, d_omega=2e-5)
    for k, n in enumerate(lengths):
        one = projected_error_states(n, 1.0, w, A=0.02, beta=betas, xi=1e-4, d_omega=2e-5)
        assert set(one) == set(by_n)
        for name in one:
            assert np.array_equal(by_n[name][k], one[name]), (name, n)
    only = projected_error_states_by_length(lengths, 1.0, w, sources="damping", A=0.02, beta=0.6, xi=1e-4)
    assert list(only) == ["damping"] and only["damping"].shape == (3, 3)
    for bad in ([], "301", [[301]], [301, 2.5], [True]):
        with pytest.raises(ValueError):
            projected_error_states_by_length(bad, 1.0, w, A=0.02, beta=0.6)
    with pytest.raises(ValueError, match="sources must be"):
        projected_error_states_by_length([301], 1.0, w, sources="gravity", A=0.02, beta=0.6)
