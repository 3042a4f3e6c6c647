"""Symbolic derivations of equations (2)-(8) with sympy: what notebook 1 shows and the tests check.

Each function derives one step and returns sympy objects; none of them
assumes the result it derives. Identities between trigonometric
expressions are proved exactly by :func:`is_identity`: with theta = gamma/2,
every angle in this problem is an integer combination of n*theta and
theta, so substituting x = exp(i theta), y = exp(i n theta) turns both
sides into rational functions of x, y and n, whose difference either
cancels to zero or does not.

Symbols: ``n`` (number of samples), ``gamma`` (omega*dt), ``k`` (= i - 1,
the sample index from 0), ``R``, ``Ac``, ``As`` (the state of (4)),
``A``, ``beta``, ``omega``, ``t``, ``xi``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

__all__ = [
    "determinant_factors",
    "symbols",
    "is_identity",
    "linear_model",
    "small_oscillation_check",
    "normal_equations",
    "gram_determinant_n3",
    "geometric_sum",
    "closed_form_sums",
    "verify_closed_form_sums",
    "closed_form_normal_matrix",
    "closed_form_determinant",
    "cramer_solution",
    "paper_R_form",
    "amplitude_phase_rule",
]


@dataclass(frozen=True)
class Symbols:
    """The sympy symbols of the derivations (:func:`symbols`): n, gamma, the indices k and i, the
    unknowns R, Ac, As, the motion's A, beta, omega, omega0, xi and t, the samples psi[i] and the
    data sums S1, S2, S3.

    Attributes
    ----------
    n, gamma, k, i, R, Ac, As, A, beta, omega, omega0, xi, t, S1, S2, S3 : sympy.Symbol
    psi : sympy.IndexedBase

    Examples
    --------
    >>> from gyrograv.model.symbolic import symbols
    >>> s = symbols()
    >>> s.gamma, s.Ac, s.psi[s.i]
    (gamma, A_c, psi[i])
    """
    n: sp.Symbol
    gamma: sp.Symbol
    k: sp.Symbol
    i: sp.Symbol
    R: sp.Symbol
    Ac: sp.Symbol
    As: sp.Symbol
    A: sp.Symbol
    beta: sp.Symbol
    omega: sp.Symbol
    omega0: sp.Symbol
    xi: sp.Symbol
    t: sp.Symbol
    psi: sp.IndexedBase
    S1: sp.Symbol
    S2: sp.Symbol
    S3: sp.Symbol


@cache
def symbols() -> Symbols:
    """The symbols every derivation here shares.

    Returns
    -------
    Symbols
        The same object on every call.

    Examples
    --------
    >>> from gyrograv.model.symbolic import symbols
    >>> symbols() is symbols()
    True
    """
    return Symbols(
        n=sp.Symbol("n", integer=True, positive=True),
        gamma=sp.Symbol("gamma", positive=True),
        k=sp.Symbol("k", integer=True, nonnegative=True),
        i=sp.Symbol("i", integer=True, positive=True),
        R=sp.Symbol("R"),
        Ac=sp.Symbol("A_c"),
        As=sp.Symbol("A_s"),
        A=sp.Symbol("A", positive=True),
        beta=sp.Symbol("beta", real=True),
        omega=sp.Symbol("omega", positive=True),
        omega0=sp.Symbol("omega_0", positive=True),
        xi=sp.Symbol("xi", nonnegative=True),
        t=sp.Symbol("t", real=True),
        psi=sp.IndexedBase("psi"),
        S1=sp.Symbol("S_1"),
        S2=sp.Symbol("S_2"),
        S3=sp.Symbol("S_3"),
    )


# --- exact identity test ----------------------------------------------------------------

def _to_rational(expr):
    """Rewrite trig functions of integer combinations of n*gamma/2 and gamma/2 as rationals in x, y.

    With theta = gamma/2, x = exp(i theta) and y = exp(i n theta): sin(a n theta + b theta) =
    (y^a x^b - y^-a x^-b)/(2i), cos likewise, exp(i (a n + b) theta) = y^a x^b (tan, cot, sec and csc
    are first written in sin and cos). Each function is replaced directly, which is the map that
    ``rewrite(sp.exp)`` and the substitution gamma = 2 theta make, without their general rewriting.
    """
    s = symbols()
    x, y = sp.symbols("x y", nonzero=True)
    theta = s.gamma / 2

    def monomial(multiple, arg):
        """y^a x^b for arg = multiple * (a n + b) theta, a and b integers."""
        a = sp.expand(arg / (multiple * theta))
        p = sp.Poly(a, s.n)
        if p.degree() > 1:
            raise ValueError(f"angle {arg} is not linear in n")
        cn = p.coeff_monomial(s.n)
        c1 = p.coeff_monomial(1)
        if not (cn.is_integer and c1.is_integer):
            raise ValueError(f"angle {arg} is not an integer combination of n*theta and theta")
        return y**cn * x**c1

    def sin(arg):
        z = monomial(1, arg)
        return (z - 1 / z) / (2 * sp.I)

    def cos(arg):
        z = monomial(1, arg)
        return (z + 1 / z) / 2

    e = sp.sympify(expr)
    e = e.replace(sp.tan, lambda u: sp.sin(u) / sp.cos(u)).replace(sp.cot, lambda u: sp.cos(u) / sp.sin(u))
    e = e.replace(sp.sec, lambda u: 1 / sp.cos(u)).replace(sp.csc, lambda u: 1 / sp.sin(u))
    e = e.replace(sp.sin, sin).replace(sp.cos, cos).replace(sp.exp, lambda u: monomial(sp.I, u))
    return e, x, y


def is_identity(lhs, rhs) -> bool:
    """True when lhs == rhs identically in n and gamma (exact; see module docstring).

    The difference, a rational function of x, y and n, is formed in sympy's field of rational
    functions over the Gaussian integers, where it is zero exactly when it is identically zero.

    Parameters
    ----------
    lhs, rhs : sympy.Expr

    Returns
    -------
    bool

    Examples
    --------
    >>> import sympy as sp
    >>> from gyrograv.model.symbolic import is_identity, symbols
    >>> g = symbols().gamma
    >>> is_identity(sp.sin(2 * g), 2 * sp.sin(g) * sp.cos(g)), is_identity(sp.sin(g), sp.cos(g))
    (True, False)
    """
    from sympy.polys.fields import sfield

    e, _, _ = _to_rational(sp.sympify(lhs) - sp.sympify(rhs))
    _, difference = sfield(e)
    return difference == 0


# --- from (2) to (4) ----------------------------------------------------------------------

def linear_model():
    """Equation (4) from (2) with xi = 0: A sin(omega t + beta) = Ac sin(omega t) + As cos(omega t).

    Returns (oscillation, expanded, {Ac: A cos beta, As: A sin beta}, True if
    Ac sin(omega t) + As cos(omega t) simplifies back to the oscillation).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import linear_model
    >>> oscillation, expanded, coefficients, ok = linear_model()
    >>> oscillation, ok
    (A*sin(beta + omega*t), True)
    """
    s = symbols()
    oscillation = s.A * sp.sin(s.omega * s.t + s.beta)
    expanded = sp.expand(sp.expand_trig(oscillation))
    Ac = expanded.coeff(sp.sin(s.omega * s.t))
    As = expanded.coeff(sp.cos(s.omega * s.t))
    ok = sp.simplify(Ac * sp.sin(s.omega * s.t) + As * sp.cos(s.omega * s.t) - oscillation) == 0
    return oscillation, expanded, {s.Ac: Ac, s.As: As}, ok


def small_oscillation_check():
    """Residual of (2) in the linearised (1) and the initial conditions simulate() uses.

    Returns (residual, phi(0), phi'(0)); the residual simplifies to 0 when
    omega = sqrt(omega0**2 - xi**2).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import small_oscillation_check
    >>> residual, phi0, rate0 = small_oscillation_check()
    >>> residual, phi0
    (0, A*sin(beta))
    """
    s = symbols()
    omega = sp.sqrt(s.omega0**2 - s.xi**2)
    phi = s.A * sp.exp(-s.xi * s.t) * sp.sin(omega * s.t + s.beta)
    residual = sp.simplify(sp.diff(phi, s.t, 2) + 2 * s.xi * sp.diff(phi, s.t) + s.omega0**2 * phi)
    return residual, sp.simplify(phi.subs(s.t, 0)), sp.simplify(sp.diff(phi, s.t).subs(s.t, 0))


# --- (5) -> (6) ----------------------------------------------------------------------------

def normal_equations():
    """The functional (5) and its normal equations (6), c x = z, by differentiation.

    Returns (F, gradient, c, z): F the functional as a sympy Sum over
    i = 1..n, gradient the three derivatives dF/dR, dF/dAc, dF/dAs, and c
    (3x3) and z (3x1) with entries that are Sums over i, such that
    gradient == 2 (c x - z).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import normal_equations
    >>> F, gradient, c, z = normal_equations()
    >>> c.shape, z.shape
    ((3, 3), (3, 1))
    """
    s = symbols()
    theta = s.gamma * (s.i - 1)
    state = [s.R, s.Ac, s.As]
    residual = s.R + s.Ac * sp.sin(theta) + s.As * sp.cos(theta) - s.psi[s.i]
    limits = (s.i, 1, s.n)
    F = sp.Sum(residual**2, limits)
    gradient = [sp.diff(F, x) for x in state]
    c = sp.zeros(3, 3)
    z = sp.zeros(3, 1)
    for row, g in enumerate(gradient):
        summand = sp.expand(g.function / 2)
        coeffs, rhs = sp.linear_eq_to_matrix([summand], state)
        for col in range(3):
            c[row, col] = sp.Sum(sp.factor(coeffs[0, col]), limits)
        z[row, 0] = sp.Sum(sp.expand(rhs[0, 0]), limits)
    return F, gradient, c, z


# --- solvability (7) ----------------------------------------------------------------------

def gram_determinant_n3():
    """The paper's 3x3 determinant for n = 3 and its zeros.

    D(alpha) = det [[1, 0, 1], [1, sin a, cos a], [1, sin 2a, cos 2a]].
    Returns (matrix, D factored, zeros of D in [0, 2 pi)).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import gram_determinant_n3
    >>> matrix, D, zeros = gram_determinant_n3()
    >>> D, zeros
    (2*(cos(alpha) - 1)*sin(alpha), {0, pi})
    """
    a = sp.Symbol("alpha", real=True)
    M = sp.Matrix([[1, sp.sin(0 * a), sp.cos(0 * a)], [1, sp.sin(a), sp.cos(a)], [1, sp.sin(2 * a), sp.cos(2 * a)]])
    D = sp.factor(sp.expand_trig(M.det()))
    zeros = sp.solveset(D, a, sp.Interval.Ropen(0, 2 * sp.pi))
    return M, D, zeros


# --- closed-form sums (8) -----------------------------------------------------------------

def geometric_sum():
    """sum_{k=0}^{n-1} exp(i gamma k) by sympy, and its Dirichlet form, proved equal.

    Returns (sympy's sum for exp(i gamma) != 1, the form
    exp(i (n-1) gamma/2) sin(n gamma/2)/sin(gamma/2), True if identical).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import geometric_sum
    >>> by_sympy, dirichlet, same = geometric_sum()
    >>> dirichlet, same
    (exp(I*gamma*(n - 1)/2)*sin(gamma*n/2)/sin(gamma/2), True)
    """
    s = symbols()
    total = sp.summation(sp.exp(sp.I * s.gamma * s.k), (s.k, 0, s.n - 1))
    general = next(expr for expr, cond in total.args if cond == True)  # noqa: E712 (sympy true)
    dirichlet = sp.exp(sp.I * (s.n - 1) * s.gamma / 2) * sp.sin(s.n * s.gamma / 2) / sp.sin(s.gamma / 2)
    return general, dirichlet, is_identity(general, dirichlet)


def closed_form_sums() -> dict:
    """The five sums of (8) over k = 0..n-1, from the geometric sum.

    sum cos, sum sin are the real and imaginary parts of the Dirichlet form;
    the squares and the product follow from sin^2 = (1 - cos 2u)/2,
    cos^2 = (1 + cos 2u)/2, sin cos = sin(2u)/2 and the same sum at 2 gamma.

    Returns
    -------
    dict
        ``"sin"``, ``"cos"``, ``"sin2"``, ``"cos2"``, ``"sincos"`` -> sympy expressions in n and gamma.

    Examples
    --------
    >>> from gyrograv.model.symbolic import closed_form_sums
    >>> closed_form_sums()["cos"]
    sin(gamma*n/2)*cos(gamma*(n - 1)/2)/sin(gamma/2)
    """
    s = symbols()
    n, g = s.n, s.gamma
    D1 = sp.sin(n * g / 2) / sp.sin(g / 2)
    sum_cos = D1 * sp.cos((n - 1) * g / 2)
    sum_sin = D1 * sp.sin((n - 1) * g / 2)
    sum_cos_2 = sum_cos.subs(g, 2 * g)
    sum_sin_2 = sum_sin.subs(g, 2 * g)
    return {
        "sin": sum_sin,
        "cos": sum_cos,
        "sin2": n / 2 - sum_cos_2 / 2,
        "cos2": n / 2 + sum_cos_2 / 2,
        "sincos": sum_sin_2 / 2,
    }


def verify_closed_form_sums(n_values=range(1, 13)) -> bool:
    """Check every closed form against the explicit finite sum for concrete n (exactly).

    For each n the explicit sum of n terms and the closed form are compared
    with :func:`is_identity` (as functions of gamma). Returns True when all agree.

    Parameters
    ----------
    n_values : iterable of int
        The n checked.

    Returns
    -------
    bool

    Examples
    --------
    >>> from gyrograv.model.symbolic import verify_closed_form_sums
    >>> verify_closed_form_sums(range(3, 4))
    True
    """
    s = symbols()
    forms = closed_form_sums()
    terms = {
        "sin": sp.sin(s.gamma * s.k),
        "cos": sp.cos(s.gamma * s.k),
        "sin2": sp.sin(s.gamma * s.k) ** 2,
        "cos2": sp.cos(s.gamma * s.k) ** 2,
        "sincos": sp.sin(s.gamma * s.k) * sp.cos(s.gamma * s.k),
    }
    for N in n_values:
        for key, term in terms.items():
            explicit = sum(term.subs(s.k, j) for j in range(N))
            if not is_identity(explicit, forms[key].subs(s.n, N)):
                return False
    return True


def closed_form_normal_matrix() -> sp.Matrix:
    """The normal matrix c_{n,gamma} of (8), rows/columns ordered (1, sin, cos).

    Returns
    -------
    sympy.Matrix, (3, 3)

    Examples
    --------
    >>> from gyrograv.model.symbolic import closed_form_normal_matrix
    >>> c = closed_form_normal_matrix()
    >>> c.shape, c[0, 0]
    ((3, 3), n)
    """
    s = symbols()
    f = closed_form_sums()
    return sp.Matrix([
        [s.n, f["sin"], f["cos"]],
        [f["sin"], f["sin2"], f["sincos"]],
        [f["cos"], f["sincos"], f["cos2"]],
    ])


@cache
def closed_form_determinant():
    """det c_{n,gamma} in factored form, proved equal to the determinant of (8).

    Derived once (the result is immutable); :func:`determinant_factors` builds on it.

    det c = (1/4) (n - sin(n gamma)/sin(gamma)) (n (n + sin(n gamma)/sin(gamma))
    - 2 sin^2(n gamma/2)/sin^2(gamma/2)). The first factor is the centred
    sum of sin^2 (halved: (n - D2)/4 with the 1/4 in front), the second twice
    the Gram determinant of {1, centred cos}. For n >= 3 both are positive
    where sin gamma != 0; at gamma = k pi the first vanishes for odd n and the
    second for even n (at even multiples both), so det c = 0 exactly there.
    Returns (factored, True if identical to det of :func:`closed_form_normal_matrix`).

    Returns
    -------
    tuple
        (the factored determinant, True if it equals det c identically).

    Examples
    --------
    >>> from gyrograv.model.symbolic import closed_form_determinant
    >>> closed_form_determinant()[1]
    True
    """
    s = symbols()
    n, g = s.n, s.gamma
    D2 = sp.sin(n * g) / sp.sin(g)
    D1 = sp.sin(n * g / 2) / sp.sin(g / 2)
    factored = sp.Rational(1, 4) * (n - D2) * (n * (n + D2) - 2 * D1**2)
    return factored, is_identity(closed_form_normal_matrix().det(method="berkowitz"), factored)


def determinant_factors(ns=(3, 4, 5, 6), seed: int = 3):
    """The two factors of det c (:func:`closed_form_determinant`), what they are, and where they vanish.

    first = (n - sin(n gamma)/sin(gamma)) / 4 is half the sum of squares of the centred sine
    sin gamma (k - (n-1)/2); second = n (n + sin(n gamma)/sin(gamma)) - 2 sin^2(n gamma/2)/sin^2(gamma/2)
    is twice the Gram determinant of the constant and the centred cosine. Returns a dict:

    - ``first``, ``second``: the two factors;
    - ``product_ok``: first * second equals the factored determinant identically;
    - ``readings_ok``: both readings hold numerically (to 1e-12) at n = 3, 4, 7, 12 and gamma drawn
      uniformly from (0.1, 3.0) by ``numpy.random.default_rng(seed)``;
    - ``limits``: {(n, gamma0): (limit of first, limit of second)} for n in ``ns`` and gamma0 in {0, pi}.

    Parameters
    ----------
    ns : tuple of int
        The n of the limits.
    seed : int
        Seed of the numerical check's gammas.

    Returns
    -------
    dict

    Examples
    --------
    The factors and their checks, without the limits (sympy takes about a second for each n;
    tests/test_symbolic.py checks those of n = 3, 4):

    >>> from gyrograv.model.symbolic import determinant_factors
    >>> f = determinant_factors(ns=())
    >>> f["first"], f["product_ok"], f["readings_ok"], f["limits"]
    (n/4 - sin(gamma*n)/(4*sin(gamma)), True, True, {})
    """
    import numpy as np
    s = symbols()
    n_sym, g_sym = s.n, s.gamma
    first = (n_sym - sp.sin(n_sym * g_sym) / sp.sin(g_sym)) / 4
    second = n_sym * (n_sym + sp.sin(n_sym * g_sym) / sp.sin(g_sym)) - 2 * sp.sin(n_sym * g_sym / 2) ** 2 / sp.sin(g_sym / 2) ** 2
    det_factored, _ = closed_form_determinant()
    product_ok = sp.expand(first * second - det_factored) == 0
    readings_ok = True
    for n, g in zip((3, 4, 7, 12), np.random.default_rng(seed).uniform(0.1, 3.0, 4)):
        centred = g * (np.arange(n) - (n - 1) / 2)
        half_sin2 = 0.5 * np.sum(np.sin(centred) ** 2)
        twice_gram = 2 * (n * np.sum(np.cos(centred) ** 2) - np.sum(np.cos(centred)) ** 2)
        readings_ok &= bool(np.isclose(float(first.subs({n_sym: n, g_sym: g})), half_sin2, rtol=1e-12))
        readings_ok &= bool(np.isclose(float(second.subs({n_sym: n, g_sym: g})), twice_gram, rtol=1e-12))
    limits = {}
    for n in ns:
        first_n, second_n = _dirichlet_polynomials(first, n), _dirichlet_polynomials(second, n)
        if not (is_identity(first_n, first.subs(n_sym, n)) and is_identity(second_n, second.subs(n_sym, n))):
            raise AssertionError(f"the Chebyshev forms of the factors at n = {n} are not identical to them")  # pragma: no cover
        for g0 in (0, sp.pi):
            limits[(n, g0)] = (first_n.subs(g_sym, g0), second_n.subs(g_sym, g0))
    return {"first": first, "second": second, "product_ok": product_ok, "readings_ok": readings_ok, "limits": limits}


def _dirichlet_polynomials(expr, n: int):
    """expr at a concrete n with its Dirichlet quotients written as polynomials: continuous in gamma.

    sin(n u)/sin(u) = U_{n-1}(cos u), the Chebyshev polynomial of the second kind, for u = gamma and
    u = gamma/2. The quotients are 0/0 at multiples of pi; the polynomials are continuous, so their
    values there are the limits (:func:`determinant_factors` proves each form identical to the
    factor it replaces with :func:`is_identity` before using it).
    """
    s = symbols()
    g = s.gamma
    quotients = {sp.sin(n * g) / sp.sin(g): sp.chebyshevu(n - 1, sp.cos(g)),
                 sp.sin(n * g / 2) / sp.sin(g / 2): sp.chebyshevu(n - 1, sp.cos(g / 2))}
    e = expr.subs(s.n, n)
    for quotient, polynomial in quotients.items():
        e = e.subs(quotient, polynomial)
    if e.has(sp.sin):  # a quotient that subs did not find (sympy matches products by their factors)
        raise ValueError(f"{expr} at n = {n} is not a polynomial in the Dirichlet quotients")
    return sp.expand(e)


def cramer_solution():
    """Cramer's rule on (8): x_j = (det c)^-1 sum_i A_ij z_i, with A_ij the cofactors.

    Returns (cofactor matrix A, det c, [R, Ac, As] as expressions in S1, S2, S3).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import cramer_solution
    >>> cofactors, det, x = cramer_solution()
    >>> cofactors.shape, len(x)
    ((3, 3), 3)
    """
    s = symbols()
    c = closed_form_normal_matrix()
    A = c.adjugate().T  # adjugate = transpose of the cofactor matrix
    det = c.det(method="berkowitz")
    z = [s.S1, s.S2, s.S3]
    solution = [sum(A[i, j] * z[i] for i in range(3)) / det for j in range(3)]
    return A, det, solution


def paper_R_form():
    """R in the paper's form (k1 S1 + k2 S2 + k3 S3) / K and the proof that it equals Cramer's R.

    Returns ({k1, k2, k3, K}, True if (k_j / K) equals A_j1 / det c for j = 1, 2, 3).

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import paper_R_form
    >>> k, same = paper_R_form()
    >>> same, k["k1"]
    (True, (n*sin(gamma) + sin(gamma*n))*sin(gamma/2)**2)
    """
    s = symbols()
    n, g = s.n, s.gamma
    h = g / 2
    k1 = sp.sin(h) ** 2 * (n * sp.sin(g) + sp.sin(n * g))
    k2 = -4 * sp.sin(h) ** 2 * sp.cos(h) * sp.sin(n * h) * sp.sin((n - 1) * h)
    k3 = -4 * sp.sin(h) ** 2 * sp.cos(h) * sp.sin(n * h) * sp.cos((n - 1) * h)
    K = n * k1 - 4 * sp.sin(h) * sp.cos(h) * sp.sin(n * h) ** 2
    A, det, _ = cramer_solution()
    ok = all(is_identity(kj * det, A[j, 0] * K) for j, kj in enumerate((k1, k2, k3)))
    return {"k1": k1, "k2": k2, "k3": k3, "K": K}, ok


def amplitude_phase_rule():
    """The paper's amplitude and phase rule, as a sympy Piecewise in (Ac, As).

    Returns
    -------
    tuple
        (A, beta) as sympy expressions in Ac, As.

    Examples
    --------
    >>> from gyrograv.model.symbolic import amplitude_phase_rule
    >>> amplitude_phase_rule()[0]
    sqrt(A_c**2 + A_s**2)
    """
    s = symbols()
    A = sp.sqrt(s.Ac**2 + s.As**2)
    beta = sp.Piecewise((sp.asin(s.As / A), s.Ac >= 0), (sp.pi - sp.asin(s.As / A), True))
    return A, beta


# --- the error analysis, (9)-(13) -----------------------------------------------------------
#
# The paper's (9) expands the true motion about the estimator's frequency to first order in
# each error source; substituting into (5) gives normal equations with the same matrix c and a
# right-hand side f built from the perturbation, so the error of the estimate is c^-1 f (its
# first component is the paper's Delta R of (11)-(13), which did not survive). Every sum in f
# has the form sum_k k^m w^k, so it has a closed form, as the sums (8) do.

SOURCES = ("nonlinearity", "damping", "nonisochronism", "frequency_mismatch", "disturbance")
"""The five error sources of the paper, in its order, as keys of every mapping here."""


@cache
def error_symbols():
    """Symbols of the error analysis: dt, xi (damping), d_omega, D, tau, and the sum base w.

    Returns
    -------
    dict
        Name -> sympy symbol (the same on every call).

    Examples
    --------
    >>> from gyrograv.model.symbolic import error_symbols
    >>> sorted(error_symbols())
    ['D', 'd_omega', 'dt', 'tau', 'w']
    """
    return {
        "dt": sp.Symbol("Delta_t", positive=True),
        "d_omega": sp.Symbol("Delta_omega", real=True),
        "D": sp.Symbol("D", real=True),
        "tau": sp.Symbol("tau", positive=True),
        "w": sp.Symbol("w"),
    }


@cache
def power_sums():
    """sum_{k=0}^{n-1} w^k (by sympy) and sum_{k=0}^{n-1} k w^k = w d/dw of it, for w != 1.

    Returns (G0, G1, True if G1 matches sympy's own summation of k w^k). Derived once (the result
    is immutable): :func:`closed_sum` uses it for every term.

    Returns
    -------
    tuple

    Examples
    --------
    >>> from gyrograv.model.symbolic import power_sums
    >>> G0, G1, ok = power_sums()
    >>> G0, ok
    ((1 - w**n)/(1 - w), True)
    """
    s, e = symbols(), error_symbols()
    w = e["w"]
    total = sp.summation(w**s.k, (s.k, 0, s.n - 1))
    G0 = next(expr for expr, cond in total.args if cond == True)  # noqa: E712
    G1 = sp.simplify(w * sp.diff(G0, w))
    direct = sp.summation(s.k * w**s.k, (s.k, 0, s.n - 1))
    direct = next(expr for expr, cond in direct.args if cond == True)  # noqa: E712
    return G0, G1, sp.simplify(G1 - direct) == 0


def closed_sum(expr):
    """sum_{k=0}^{n-1} expr in closed form, for expr a sum of c k^m exp(lambda k) sin/cos terms (m <= 1).

    The summand is rewritten in exponentials; each term c k^m exp(lambda k) becomes c G_m(e^lambda)
    with the closed forms of :func:`power_sums`, or n, n(n-1)/2 where lambda = 0.

    Parameters
    ----------
    expr : sympy.Expr
        In the symbol k of :func:`symbols`.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> from gyrograv.model.symbolic import closed_sum, symbols
    >>> closed_sum(symbols().k)
    n*(n - 1)/2
    """
    s, e = symbols(), error_symbols()
    G0, G1, _ = power_sums()
    k = s.k
    expanded = sp.expand(sp.powsimp(sp.expand(sp.sympify(expr).rewrite(sp.exp)), combine="exp"))
    total = 0
    for term in sp.Add.make_args(expanded):
        coeff, kpart = term.as_independent(k, as_Add=False)
        m, rest = 0, sp.Integer(1)
        for factor in sp.Mul.make_args(kpart):
            base, power = factor.as_base_exp()
            if base == k and power.is_Integer:
                m += int(power)
            else:
                rest *= factor
        rest = sp.powsimp(rest, combine="exp")
        if rest == 1:
            lam = sp.Integer(0)
        elif isinstance(rest, sp.exp) and not sp.expand(rest.args[0] / k).has(k):
            lam = sp.expand(rest.args[0] / k)
        else:
            raise ValueError(f"term {term} is not of the form k^m exp(lambda k)")
        if m > 1:
            raise ValueError(f"term {term}: only k^0 and k^1 are supported")
        if lam == 0:
            total += coeff * (s.n if m == 0 else s.n * (s.n - 1) / 2)
        else:
            total += coeff * (G0 if m == 0 else G1).subs(e["w"], sp.exp(lam))
    return total


def first_order_perturbations():
    """Expansion (9): the true motion to first order in each error source, at the estimator's omega.

    The true precession angle (the paper's solution of (1) with sin phi ~ phi - phi^3/6, damping as
    the paper writes it) is

        phi = A e^{-xi t} sin(p t + beta) + (A^3/192) e^{-3 xi t} sin 3(p t + beta),
        p   = omega + Delta_omega - omega A^2/16,

    plus the disturbance D e^{-t/tau}. Each source gets a bookkeeping factor eps_j; the
    perturbation of source j is d phi / d eps_j at eps = 0 (the disturbance is exactly linear in D).
    Time is sampled, t = k dt, with gamma = omega dt.

    Returns (phi with bookkeeping factors, {source: perturbation as a function of k}).

    Returns
    -------
    tuple
        (sympy.Expr, dict of source -> sympy.Expr in k).

    Examples
    --------
    >>> from gyrograv.model.symbolic import first_order_perturbations
    >>> phi, perturbation = first_order_perturbations()
    >>> list(perturbation)
    ['nonlinearity', 'damping', 'nonisochronism', 'frequency_mismatch', 'disturbance']
    """
    phi, terms = _first_order_perturbations()
    return phi, dict(terms)  # derived once; the caller gets its own dict


@cache
def _first_order_perturbations():
    """:func:`first_order_perturbations`, derived once."""
    s, e = symbols(), error_symbols()
    eps = sp.symbols("epsilon_1:5")
    t = s.k * e["dt"]
    omega = s.gamma / e["dt"]
    p = omega + eps[3] * e["d_omega"] - eps[2] * omega * s.A**2 / 16
    theta = p * t + s.beta
    phi = (s.A * sp.exp(-eps[1] * s.xi * t) * sp.sin(theta)
           + eps[0] * s.A**3 / 192 * sp.exp(-3 * eps[1] * s.xi * t) * sp.sin(3 * theta))
    at_zero = {x: 0 for x in eps}
    terms = {name: sp.simplify(sp.diff(phi, eps[j]).subs(at_zero)) for j, name in enumerate(SOURCES[:4])}
    terms["disturbance"] = e["D"] * sp.exp(-t / e["tau"])
    return phi, terms


@cache
def error_right_hand_sides():
    """For each source, f = [sum e, sum e sin(gamma k), sum e cos(gamma k)] in closed form.

    The first-order estimation error of [R, Ac, As] caused by the perturbation e is c^-1 f,
    with c the normal matrix of (6) and (8); Delta R is its first component (the paper's (11)).

    Returns
    -------
    dict
        Source -> [sum e, sum e sin, sum e cos], sympy expressions.

    Examples
    --------
    >>> from gyrograv.model.symbolic import error_right_hand_sides
    >>> list(error_right_hand_sides())
    ['nonlinearity', 'damping', 'nonisochronism', 'frequency_mismatch', 'disturbance']
    """
    s = symbols()
    _, terms = first_order_perturbations()
    regressors = (1, sp.sin(s.gamma * s.k), sp.cos(s.gamma * s.k))
    return {name: tuple(closed_sum(term * r) for r in regressors) for name, term in terms.items()}


def verify_error_sums(n_values=(3, 4, 7)) -> bool:
    """Check each closed-form right-hand side against the explicit finite sum for concrete n.

    Compared numerically in 30-digit arithmetic at a generic point (a closed form and an explicit
    sum that agree there to 25 digits for several n agree as functions: both are analytic).

    Parameters
    ----------
    n_values : tuple of int
        The n checked.

    Returns
    -------
    bool

    Examples
    --------
    One n (the default three take a few seconds more; tests/test_errors.py runs them):

    >>> from gyrograv.model.symbolic import verify_error_sums
    >>> verify_error_sums((3,))
    True
    """
    import mpmath

    s, e = symbols(), error_symbols()
    _, terms = first_order_perturbations()
    point = {s.A: sp.Rational(3, 50), s.beta: sp.Rational(7, 10), s.gamma: sp.Rational(37, 100),
             s.xi: sp.Rational(1, 1000), e["dt"]: sp.Rational(3, 2), e["d_omega"]: sp.Rational(1, 500),
             e["D"]: sp.Rational(1, 100), e["tau"]: sp.Rational(40)}
    closed = error_right_hand_sides()
    regressors = (1, sp.sin(s.gamma * s.k), sp.cos(s.gamma * s.k))
    with mpmath.workdps(30):
        for name, term in terms.items():
            for j, r in enumerate(regressors):
                summand, form = (term * r).subs(point), closed[name][j].subs(point)  # the point once, then each n
                for N in n_values:
                    explicit = sum(summand.subs(s.k, kk) for kk in range(N))
                    value = sp.N(form.subs(s.n, N), 30)
                    if abs(sp.N(explicit, 30) - value) > sp.Float(10) ** -25:
                        return False
    return True


# --- the nonlinear pendulum: Lindstedt-Poincare ------------------------------------------------

def lindstedt_poincare():
    """Derive p = omega0 (1 - a^2/16) and A1 = a^3/192 from (1) with sin phi ~ phi - phi^3/6, xi = 0.

    Ansatz: phi = a phi1(theta) + a^3 phi3(theta), theta = p t + beta, p^2 = omega0^2 (1 + q a^2).
    Order a gives phi1 = sin(theta); at order a^3 the secular (sin theta) part of the forcing must
    vanish, which fixes q, and the rest is the third harmonic.

    Returns a dict: ``q`` (= -1/8), ``frequency`` (p/omega0 to order a^2, = 1 - a^2/16),
    ``phi3`` (= sin(3 theta)/192), ``forcing`` (the order-a^3 right-hand side),
    ``exact_series`` (the exact pendulum frequency pi/(2 K(sin^2(a/2))) to order a^4).

    Returns
    -------
    dict
        As above, and ``a``, ``theta`` (the symbols) and ``solves`` (True if ``phi3`` solves the
        order-a^3 equation phi3'' + phi3 = ``forcing``).

    Examples
    --------
    >>> from gyrograv.model.symbolic import lindstedt_poincare
    >>> lp = lindstedt_poincare()
    >>> lp["q"], lp["frequency"], lp["phi3"], lp["solves"]
    (-1/8, 1 - a**2/16, sin(3*theta)/192, True)

    The exact pendulum's frequency agrees to order a^2:

    >>> lp["exact_series"]
    a**4/3072 - a**2/16 + 1
    """
    a = sp.Symbol("a", positive=True)
    theta = sp.Symbol("theta", real=True)
    q, B = sp.symbols("q B")
    phi1 = sp.sin(theta)
    # p^2 phi'' + omega0^2 (phi - phi^3/6) = 0, divided by omega0^2, order a^3:
    # phi3'' + phi3 = -q phi1'' + phi1^3 / 6
    forcing = sp.expand(-q * sp.diff(phi1, theta, 2) + phi1**3 / 6)
    secular = sp.integrate(forcing * sp.sin(theta), (theta, 0, 2 * sp.pi)) / sp.pi
    q_value = sp.solve(secular, q)[0]
    remaining = sp.simplify(forcing.subs(q, q_value))
    phi3 = B * sp.sin(3 * theta)
    B_value = sp.solve(sp.simplify(sp.diff(phi3, theta, 2) + phi3 - remaining).subs(theta, sp.pi / 6), B)[0]
    phi3 = phi3.subs(B, B_value)
    ok = sp.simplify(sp.diff(phi3, theta, 2) + phi3 - remaining) == 0
    frequency = sp.series(sp.sqrt(1 + q_value * a**2), a, 0, 3).removeO()
    exact = sp.series(sp.pi / (2 * sp.elliptic_k(sp.sin(a / 2) ** 2)), a, 0, 6).removeO()
    return {"a": a, "theta": theta, "q": q_value, "frequency": frequency, "phi3": phi3,
            "forcing": remaining, "solves": ok, "exact_series": exact}
