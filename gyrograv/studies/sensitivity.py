"""How each scenario-dependent verdict moves with the choices behind the nominal scenario.

T0, A and the noise of :data:`gyrograv.scenario.NOMINAL` come from a gyro-theodolite
(Williams & Belling 1967); the damping xi, the frequency mismatch Delta omega, the disturbance
D, tau and the phase beta are the book's choices. Each verdict that depends on them rests on a
quantity with a threshold (three periods beat 2.5 when a ratio is below 1, the compensation
gains "more than twofold" when a ratio exceeds 2, ...). :func:`quantities` computes every such
quantity for a scenario from the first-order error terms (:mod:`gyrograv.errors`, by the
vectorised projection route: no simulation, no Monte Carlo), and :func:`sweep` varies one
parameter at a time over :data:`GRIDS` and says where each quantity crosses its threshold.

The first-order route is the cheap stand-in for what the chapters simulate; chapter 3 holds it
to the simulated values at the nominal scenario. Its compensation as an instrument removes
the nonlinearity and non-isochronism terms exactly and leaves, of the damping term, the
calibration error's share; second-order remainders are not in it.

Units: radians and seconds in; the quantities are ratios, counts or arcseconds as
:data:`QUANTITIES` says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..estimators.errors import projected_error_states
from ..model.scenario import NOMINAL
from ..units import ARCSEC

__all__ = ["Quantity", "QUANTITIES", "GRIDS", "quantities", "sweep", "flips", "table", "ranges"]


@dataclass(frozen=True)
class Quantity:
    """A number a verdict rests on, and the side of its threshold on which the verdict's check holds.

    Attributes
    ----------
    claim : str
        The verdict's name.
    says : str
        What the number is, in words.
    threshold : float
    holds_below : bool
        The check holds below the threshold (else above it).

    Examples
    --------
    >>> from gyrograv.studies.sensitivity import QUANTITIES
    >>> q = QUANTITIES["three-periods"]
    >>> q.threshold, q.holds(0.5), q.holds(2.0)
    (1.0, True, False)
    """

    claim: str
    says: str
    threshold: float
    holds_below: bool

    def holds(self, value: float) -> bool:
        """Whether the check holds at ``value``.

        Parameters
        ----------
        value : float

        Returns
        -------
        bool

        Examples
        --------
        >>> from gyrograv.studies.sensitivity import Quantity
        >>> Quantity("demo", "a ratio (above 2)", 2.0, holds_below=False).holds(3.0)
        True
        """
        return bool(value < self.threshold) if self.holds_below else bool(value > self.threshold)


QUANTITIES = {
    "three-periods": Quantity("three-periods", "size of the error at 3 T0 / at 2.5 T0 (3 T0 better below 1)", 1.0, True),
    "optimal-ratio": Quantity("optimal-ratio", "worst-phase error of the oscillatory sources, 2.5 T0 / 3 T0 (half-integer 10× better below 0.1)", 0.1, True),
    "twofold-gain": Quantity("twofold-gain", "RMS over phases, uncompensated / as an instrument (ξ 10 % off), 3 T0 (twofold above 2)", 2.0, False),
    "compensation": Quantity("compensation", "RMS over phases, uncompensated / with the true parameters, 3 T0, first order (what is left is the noise; above 2)", 2.0, False),
    "noise-ratio": Quantity("ten-to-thirty-mgal", "uncompensated error at 3 T0 / σ_R (above 10)", 10.0, False),
    "monotonic-disturbance": Quantity("monotonic-disturbance", "rising steps of the size of ΔR5 over 0.25–8 T0 in 0.05 T0 (monotone at 0)", 0.5, True),
}
"""Each quantity :func:`quantities` returns, with its verdict and threshold."""

GRIDS = {
    "scale": ("ξ and Δω / nominal, together", (0.0, 0.01, 0.03, 0.1, 0.3, 1.0),
              "from the paper's assumptions (no damping, the frequency known) to the nominal values"),
    "xi": ("ξ / nominal", (0.0, 0.1, 0.3, 1.0, 3.0, 10.0),
           "from none to tenfold (the amplitude then falls by 65 % in 10 periods; ξ T_C = 0.3 at 3 T0, still first order)"),
    "dw": ("Δω / ω0", (0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2),
           "from the frequency known to 1 % off (chapter 7's 'told roughly')"),
    "D": ("D [arcsec]", (0.0, 1.0, 3.0, 10.0, 30.0, 100.0), "from no transient to ten times the nominal"),
    "tau": ("τ / T0", (0.05, 0.1, 0.25, 0.5, 1.0, 2.0), "chapter 3's six time constants"),
    "beta": ("β [rad]", (0.0, 0.6, 1.2, 1.8, 2.4, 3.0), "half a turn (the errors change sign over the other half)"),
    "sigma": ("noise [arcsec]", (0.5, 1.0, 2.0, 5.0, 10.0), "from a fine digital sensor to twice the GAK1's least count"),
    "xi_error": ("damping calibration error", (-0.3, -0.1, 0.0, 0.1, 0.3), "both signs, up to 30 %"),
}
"""The one-at-a-time grids: the parameter, its values and why that range."""

_PHASES = 36
_INSTRUMENT_XI_ERROR = 0.1


def _scenario(base, parameter, value):
    if parameter == "scale":
        return replace(base, damping=value * base.damping, frequency_mismatch=value * base.frequency_mismatch)
    if parameter == "xi_error":
        return base
    if parameter == "xi":
        return replace(base, damping=value * base.damping)
    if parameter == "dw":
        return replace(base, frequency_mismatch=value * base.omega0)
    if parameter == "D":
        return replace(base, disturbance_D=value * ARCSEC)
    if parameter == "tau":
        return replace(base, disturbance_tau=value * base.precession_period)
    if parameter == "beta":
        return replace(base, phase=value)
    if parameter == "sigma":
        return replace(base, noise_sd=value * ARCSEC)
    raise ValueError(f"unknown parameter {parameter!r}; allowed: {sorted(GRIDS)}")


@lru_cache(maxsize=64)
def _sigma_r_per_unit_noise(n, dt, omega):
    """sqrt of (H^T H)^-1 [0, 0] for a record of n samples at omega: sigma_R per unit noise."""
    k = np.arange(n) * dt * omega
    H = np.column_stack([np.ones(n), np.sin(k), np.cos(k)])
    return math.sqrt(np.linalg.inv(H.T @ H)[0, 0])


def _states(sc, periods, betas, **override):
    p = dict(A=sc.amplitude, beta=betas, xi=sc.damping, d_omega=sc.frequency_mismatch, D=sc.disturbance_D,
             tau=sc.disturbance_tau)
    p.update(override)
    states = projected_error_states(sc.n_samples(periods), sc.sampling_step, sc.omega_used, **p)
    return {name: s[..., 0] for name, s in states.items()}


def quantities(scenario=NOMINAL, *, xi_error: float = _INSTRUMENT_XI_ERROR, monotone: bool = True) -> dict:
    """Every quantity of :data:`QUANTITIES` for one scenario, from the first-order terms.

    Over phases means over :data:`_PHASES` phases spread over a full turn, noise added in
    quadrature as the noise-limited sigma_R; the others (three-periods, the noise ratio) use the
    scenario's own phase. ``xi_error`` is the instrument's relative damping-calibration error. ``monotone=False`` skips the costlier disturbance count (it depends on
    tau / T0 and dt only).

    Parameters
    ----------
    scenario : Scenario
    xi_error : float
        Relative damping-calibration error of the instrument.
    monotone : bool
        Compute the disturbance count too.

    Returns
    -------
    dict
        Key of :data:`QUANTITIES` -> value.

    Examples
    --------
    >>> from gyrograv.studies.sensitivity import quantities
    >>> q = quantities(monotone=False)
    >>> sorted(q)
    ['compensation', 'noise-ratio', 'optimal-ratio', 'three-periods', 'twofold-gain']
    >>> round(q["three-periods"], 1)
    6.2
    """
    sc = scenario
    betas = 2 * math.pi * np.arange(_PHASES) / _PHASES
    out = {}
    at = {P: sum(_states(sc, P, sc.phase).values()) for P in (2.5, 3.0)}
    out["three-periods"] = float(abs(at[3.0]) / abs(at[2.5])) if at[2.5] != 0 else math.inf
    worst = {P: float(np.max(np.abs(sum(_states(sc, P, betas, D=0.0).values())))) for P in (2.5, 3.0)}
    out["optimal-ratio"] = worst[2.5] / worst[3.0] if worst[3.0] > 0 else math.inf
    terms = _states(sc, 3.0, betas)
    sigma_r = sc.noise_sd * _sigma_r_per_unit_noise(sc.n_samples(3.0), sc.sampling_step, sc.omega_used)
    unc = math.sqrt(float(np.mean(sum(terms.values()) ** 2)) + sigma_r**2)
    instrument_left = terms["frequency_mismatch"] + terms["disturbance"] - xi_error * terms["damping"]
    inst = math.sqrt(float(np.mean(instrument_left**2)) + sigma_r**2)
    out["twofold-gain"] = unc / inst if inst > 0 else math.inf
    out["compensation"] = unc / sigma_r if sigma_r > 0 else math.inf
    out["noise-ratio"] = float(abs(at[3.0])) / sigma_r if sigma_r > 0 else math.inf
    if monotone:
        out["monotonic-disturbance"] = float(_rising_steps(sc.precession_period, sc.sampling_step, sc.disturbance_tau))
    return out


@lru_cache(maxsize=32)
def _rising_steps(T0, dt, tau):
    sc = replace(NOMINAL, precession_period=T0, sampling_step=dt, disturbance_tau=tau)
    grid = np.arange(0.25, 8.0001, 0.05)
    d5 = np.array([abs(projected_error_states(sc.n_samples(P), dt, sc.omega0, A=0.0, beta=0.0, D=1.0, tau=tau)
                       ["disturbance"][0]) for P in grid])
    return int(np.sum(np.diff(d5) > 0))


def sweep(parameter: str, base=NOMINAL) -> tuple[tuple, list]:
    """The quantities at each value of one parameter's grid (:data:`GRIDS`), the others nominal.

    Returns (the grid's values, a list of :func:`quantities` dicts). The disturbance count is
    computed only on the tau grid (the only one that moves it).

    Parameters
    ----------
    parameter : str
        A key of :data:`GRIDS`.
    base : Scenario

    Returns
    -------
    tuple
        (values, list of dict).

    Raises
    ------
    ValueError
        An unknown parameter.

    Examples
    --------
    >>> from gyrograv.studies.sensitivity import sweep
    >>> values, series = sweep("beta")
    >>> values, round(series[4]["three-periods"], 2)
    ((0.0, 0.6, 1.2, 1.8, 2.4, 3.0), 0.56)
    """
    if parameter not in GRIDS:
        raise ValueError(f"unknown parameter {parameter!r}; allowed: {sorted(GRIDS)}")
    values = GRIDS[parameter][1]
    if parameter == "xi_error":
        return values, [quantities(base, xi_error=v, monotone=False) for v in values]
    return values, [quantities(_scenario(base, parameter, v), monotone=parameter == "tau") for v in values]


def flips(values, series, quantity: Quantity) -> str:
    """Where along a grid the check of ``quantity`` changes, as text: "holds throughout", "fails
    throughout", or the grid intervals in which it flips ("flips between 0.3 and 1").

    Parameters
    ----------
    values : sequence of float
        The grid.
    series : sequence of float
        The quantity along it.
    quantity : Quantity

    Returns
    -------
    str

    Examples
    --------
    >>> from gyrograv.studies.sensitivity import QUANTITIES, flips
    >>> flips((0, 1, 2, 3), (6.8, 1.9, 0.6, 2.8), QUANTITIES["three-periods"])
    'flips between 1 and 2; between 2 and 3'
    """
    held = [quantity.holds(s) for s in series]
    if all(held):
        return "holds throughout"
    if not any(held):
        return "fails throughout"
    where = [f"{_fmt(a)} and {_fmt(b)}" for a, b, h0, h1 in zip(values, values[1:], held, held[1:]) if h0 != h1]
    return "flips between " + "; between ".join(where)


def _fmt(x: float) -> str:
    """Two significant digits, without an exponent (1.8, 0.065, 210, 1100)."""
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    rounded = float(f"{x:.2g}")
    return f"{rounded:.0f}" if abs(rounded) >= 10 else f"{rounded:.{max(0, 1 - math.floor(math.log10(abs(rounded))))}f}".rstrip("0").rstrip(".")


def table(sweeps: dict, nominal: dict) -> str:
    """The sensitivity table as Markdown: one row per quantity and parameter that moves it.

    ``sweeps`` maps parameter -> the result of :func:`sweep`; ``nominal`` is
    :func:`quantities` at the nominal scenario. Values are printed to two significant digits.

    Parameters
    ----------
    sweeps : dict
        Parameter -> :func:`sweep`'s result.
    nominal : dict
        :func:`quantities` at the nominal scenario.

    Returns
    -------
    str

    Examples
    --------
    >>> from gyrograv.studies.sensitivity import quantities, sweep, table
    >>> text = table({"beta": sweep("beta")}, quantities(monotone=False))
    >>> text.splitlines()[0]
    '| verdict | the number it rests on | nominal | varied | its values over the grid | where the check flips |'
    """
    lines = ["| verdict | the number it rests on | nominal | varied | its values over the grid | where the check flips |",
             "|---|---|---|---|---|---|"]
    for key, q in QUANTITIES.items():
        for parameter in (p for p in GRIDS if p in sweeps):
            label = GRIDS[parameter][0]
            values, results = sweeps[parameter]
            if key not in results[0]:
                continue
            series = [r[key] for r in results]
            if np.allclose(series, series[0], rtol=1e-6, atol=0.0):
                continue   # the quantity does not depend on this parameter
            cells = ", ".join(f"{_fmt(s)} at {_fmt(v)}" for v, s in zip(values, series))
            lines.append(f"| {q.claim} | {q.says} | {_fmt(nominal[key])} | {label} | {cells} | {flips(values, series, q)} |")
    return "\n".join(lines)


def ranges() -> str:
    """The grids of :data:`GRIDS` as a Markdown list: each parameter, its values and why that range.

    Returns
    -------
    str

    Examples
    --------
    >>> from gyrograv.studies.sensitivity import ranges
    >>> ranges().splitlines()[0][:40]
    '- **ξ and Δω / nominal, together**: 0, 0'
    """
    return "\n".join(f"- **{label}**: {', '.join(_fmt(v) for v in values)}; {why}." for label, values, why in GRIDS.values())
