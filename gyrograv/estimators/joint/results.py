"""The joint fit's results: :class:`JointEstimate` (one record), :class:`JointBatch` (a batch, as arrays
over its records) and :class:`Start` (where a fit's search starts).

Each answers the interface every result shares (:mod:`gyrograv.result`). A result's derived parameters
(A, beta and the period, from Ac, As and omega) and their standard errors are computed when it is
made, from its covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ... import _validation as v
from ..lsq import amplitude_phase_standard_errors
from ...model.motion import joint_signal, signal
from ...result import Result

__all__ = ["JointEstimate", "JointBatch", "Start"]


@dataclass(frozen=True)
class JointEstimate(Result):
    """Result of :func:`fit_joint` (radians, seconds, rad/s, 1/s).

    ``covariance`` is over ``names`` in that order (R, Ac, As, omega, then xi, D, tau, r, r2, r3, H3s,
    H3c as fitted). ``parameters`` holds every parameter the fit reports: those of ``names``, and
    A, beta and the period 2 pi / omega derived from them; ``standard_errors`` has the same keys
    (white noise, or the noise model of ``whiten``), those of A and beta by the delta method on
    the covariance of (Ac, As) (NaN when the fit did not converge: those of ``names`` are then
    inf, the covariance being unknown), the period's from omega's; ``standard_error``
    is R's. ``converged`` says whether the solver met its tolerances. ``epoch`` is the first stamp
    the fit was given (0 for ``dt``): ``fitted(t)`` takes times on that clock (``gyrograv.result``).
    A fit of one record (:func:`fit_joint`) keeps what it computed at its solution (``residuals``,
    ``whitened``, ``jacobian``); the estimates of a batch keep none of them.

    Attributes
    ----------
    R : float
        The zero, radians (with ``drift``: the zero at the first sample).
    A, beta : float
        Amplitude (radians) and phase (radians, in (-pi, pi]) of the swing at the first sample;
        ``Ac`` = A cos(beta) and ``As`` = A sin(beta) are properties.
    omega : float
        Angular frequency of the swing, rad/s.
    xi : float
        Damping, 1/s (0 where it was not fitted).
    D, tau : float
        The disturbance D exp(-t/tau): radians and seconds (0 and inf where it was not fitted).
    covariance : ndarray, shape (p, p)
        Covariance of the fitted parameters over ``names``, in their units (radians, rad/s, 1/s,
        s): white noise of the residuals' variance, or the noise model of ``whiten``. All inf
        where the fit did not converge.
    names : tuple of str
        The p fitted parameters, in the order of ``covariance``.
    standard_errors : dict
        Name -> standard error, over the keys of ``parameters`` (``names``, and A, beta and the
        period, derived as above).
    residual_rms : float
        Root mean square of the raw residuals, radians.
    converged : bool
        Whether the solver met its tolerances and the parameters are identifiable.
    message : str
        The solver's message, or why the fit is not converged.
    r : float
        Drift rate of the zero, rad/s (0 unless ``drift``).
    r2, r3 : float
        A curving zero's quadratic and cubic coefficients, rad/s^2 and rad/s^3 (0 unless ``drift`` is 2 or 3):
        the zero is R + r t + r2 t^2 + r3 t^3.
    h3s, h3c : float
        The third harmonic's sine and cosine amplitudes at the first sample, radians (0 unless
        ``harmonic``).
    chirp : tuple of float
        The fixed phase bend (c, xi_c) of ``chirp_phase``, rad/s and 1/s ((0, 0): none).
    epoch : float
        The first stamp the fit was given, s (0 for ``dt``).
    residuals : ndarray, shape (n,), or None
        The record less the fitted curve at its times, radians (None for a batch's estimate).
    whitened : ndarray, shape (n,), or None
        The residuals whitened by the noise model of ``whiten`` (the residuals themselves under
        white noise).
    jacobian : ndarray, shape (n, p), or None
        The model's Jacobian over ``names`` at the solution, whitened the same way: ``covariance``
        is the residuals' variance times (J^T J)^-1 of it.

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(900.0)
    >>> psi = 1e-4 + np.exp(-1e-3 * t) * 1e-2 * np.sin(2 * np.pi * t / 300 + 0.3)
    >>> psi = psi + 1e-6 * np.random.default_rng(0).standard_normal(t.size)
    >>> j = gg.fit_joint(psi, omega_guess=2 * np.pi / 300, t=t + 5e8)
    >>> j.converged, [k for k in j.parameters if k not in j.standard_errors]
    (True, [])
    >>> bool(np.sqrt(np.mean((psi - j.fitted(t + 5e8)) ** 2)) < 2e-6)   # fitted on the input's clock
    True
    """

    R: float
    A: float
    beta: float
    omega: float
    xi: float
    D: float
    tau: float
    covariance: np.ndarray
    names: tuple
    standard_errors: dict
    residual_rms: float
    converged: bool
    message: str
    r: float = 0.0
    r2: float = 0.0
    r3: float = 0.0
    h3s: float = 0.0
    h3c: float = 0.0
    chirp: tuple = (0.0, 0.0)
    epoch: float = 0.0
    residuals: np.ndarray | None = field(default=None, compare=False, repr=False)
    whitened: np.ndarray | None = field(default=None, compare=False, repr=False)
    jacobian: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        # the derived parameters' standard errors, always recomputed from the covariance (a rescaled or
        # replaced estimate carries the new one)
        names = list(self.names)
        se = {k: float(x) for k, x in self.standard_errors.items() if k not in _DERIVED}
        if "Ac" in names and "As" in names:
            ia, ib = names.index("Ac"), names.index("As")
            C = np.asarray(self.covariance, dtype=float)
            sub = C[np.ix_([ia, ib], [ia, ib])] if C.shape == (len(names), len(names)) else np.full((2, 2), np.nan)
            if not (self.converged and np.all(np.isfinite(sub))):
                sub = np.full((2, 2), np.nan)
            se_A, se_beta = amplitude_phase_standard_errors(self.Ac, self.As, sub)
            se["A"], se["beta"] = float(se_A), float(se_beta)
        if "omega" in names:
            with np.errstate(all="ignore"):   # an estimate far out of scale has its period's inf or NaN
                se["period"] = float(2 * np.pi * np.float64(se.get("omega", math.nan)) / np.float64(self.omega) ** 2)
        object.__setattr__(self, "standard_errors", se)

    @property
    def parameters(self) -> dict:
        """Every parameter the fit reports, those of ``names`` and A, beta and the period (class docstring)."""
        values = {"R": self.R, "Ac": self.Ac, "As": self.As, "omega": self.omega, "xi": self.xi, "D": self.D,
                  "tau": self.tau, "r": self.r, "r2": self.r2, "r3": self.r3, "H3s": self.h3s, "H3c": self.h3c}
        out = {k: float(values[k]) for k in self.names}
        if "Ac" in out:
            out.update(A=float(self.A), beta=float(self.beta))
        if "omega" in out:
            with np.errstate(divide="ignore"):
                out["period"] = float(2 * np.pi / np.float64(self.omega))
        return out

    @property
    def standard_error(self) -> float:
        """The standard error of R (``standard_errors["R"]``; NaN where the fit gives none)."""
        return float(self.standard_errors.get("R", math.nan))

    @property
    def Ac(self) -> float:
        """A cos(beta), rad."""
        return self.A * math.cos(self.beta)

    @property
    def As(self) -> float:
        """A sin(beta), rad."""
        return self.A * math.sin(self.beta)

    def fitted(self, t) -> np.ndarray:
        """The fitted signal R + exp(-xi t) (Ac sin(omega t) + As cos(omega t)) [+ D exp(-t/tau)] [+ r t [+ r2 t^2 + r3 t^3]],
        t counted from the first sample, at times ``t`` (s, on the input's clock: the stamps the fit was given,
        else from the first sample)."""
        t = v.evaluation_times(t) - self.epoch
        with np.errstate(over="ignore", invalid="ignore"):  # far from the record the damped swing overflows:
            out = self.curve(t)                             # finite_curve refuses it, naming t
        return v.finite_curve(out)

    def curve(self, t: np.ndarray) -> np.ndarray:
        """:meth:`fitted` at times ``t`` from the first sample (s), for a kernel that has checked ``t``: the
        signal (``gyrograv.model.motion.joint_signal``), unchecked (values that overflow come back as they are)."""
        return joint_signal(t, self.R, self.A, self.beta, self.omega, self.xi, self.D, self.tau, r=self.r,
                            r2=self.r2, r3=self.r3, h3=(self.h3s, self.h3c), chirp=self.chirp)

    def physical_parameters(self) -> tuple[dict, dict]:
        """The parameters as a user reads them, and their standard errors: two dicts over R, A, beta,
        omega, xi (then D and tau when fitted) and the period 2 pi / omega.

        The standard errors of A and beta come from those of (Ac, As) by the delta method on the
        covariance (NaN when the fit did not converge); the period's from omega's.
        """
        se = dict(self.standard_errors)   # A's and beta's by the delta method (__post_init__)
        params = {"R": self.R, "A": self.A, "beta": self.beta, "omega": self.omega, "xi": self.xi}
        ses = {"R": se["R"], "A": se["A"], "beta": se["beta"], "omega": se["omega"], "xi": se.get("xi", math.nan)}
        names = list(self.names)
        if "D" in names:
            params.update(D=self.D, tau=self.tau)
            ses.update(D=se["D"], tau=se["tau"])
        for name in ("r", "r2", "r3"):
            if name in names:
                params[name] = getattr(self, name)
                ses[name] = se[name]
        if "H3s" in names:
            params.update(H3s=self.h3s, H3c=self.h3c)
            ses.update(H3s=se["H3s"], H3c=se["H3c"])
        params["period"] = 2 * math.pi / self.omega
        ses["period"] = 2 * math.pi * ses["omega"] / self.omega**2
        return params, ses

    def _items(self):
        from ..._display import angle, angle_pm, measured

        se = self.standard_errors
        items = [("R", angle_pm(self.R, se.get('R', math.nan))),
                 ("amplitude", angle(self.A)),
                 ("period", measured(2 * math.pi / self.omega, 2 * math.pi * se.get('omega', math.nan) / self.omega**2,
                                     " s")),
                 ("xi", measured(self.xi, se.get('xi', math.nan), " 1/s"))]
        if self.D != 0.0 or "D" in self.names:
            items += [("D", angle_pm(self.D, se.get('D', math.nan))),
                      ("tau", measured(self.tau, se.get('tau', math.nan), " s"))]
        return items

    def __repr__(self) -> str:
        from ..._display import angle, call

        return call("JointEstimate", self._items()[:1] + [(k, v.split(" +/- ")[0]) for k, v in self._items()[1:]]
                    + [("residual_rms", angle(self.residual_rms)), ("converged", self.converged)])

    def summary(self) -> str:
        """A fit report: every parameter with its standard error (arcseconds, rad, seconds, 1/s); the standard
        errors are those of the noise model the fit was whitened by (white noise unless ``whiten`` was given)."""
        from ..._display import angle, angle_pm, lines, parameters

        se = self.standard_errors
        return lines([("method", "joint fit" + ("" if self.converged else "  (NOT converged: " + self.message + ")")),
                      ("R", angle_pm(self.R, se.get("R", math.nan)))] + parameters(self.parameters, se)
                     + [("residual RMS", angle(self.residual_rms))])


_DERIVED = ("A", "beta", "period")
"""The parameters a :class:`JointEstimate` derives from those it fits (their standard errors too)."""


@dataclass(frozen=True)
class Start:
    """Where a joint fit's search starts: the frequency, the damping and the disturbance's time constant of a
    fit of a record of the same motion (what :func:`fit_joint`'s ``start`` takes from it).

    Parameters
    ----------
    omega : float
        Angular frequency, rad/s.
    xi : float
        Damping, 1/s.
    tau : float
        The disturbance's time constant, s (inf: none).

    Examples
    --------
    >>> from gyrograv.estimators.joint import Start
    >>> Start(omega=0.01496, xi=2.5e-5, tau=180.0).tau
    180.0
    """

    omega: float
    xi: float
    tau: float = math.inf

    def __post_init__(self):
        v.positive_finite(self.omega, "omega")
        v.nonnegative_finite(abs(self.xi), "xi")
        if not (self.tau > 0):
            raise ValueError(f"tau must be > 0 (inf: no disturbance), got {self.tau!r}")


@dataclass(frozen=True)
class JointBatch(Result):
    """The joint fit of a batch of records (:func:`fit_joint_linearised`): arrays over the records.

    ``values`` and ``value_errors`` have shape (m, p) over ``names`` (R, Ac, As, omega, then xi,
    D, tau as fitted; radians, rad/s, 1/s, s): the parameters and their standard errors (white
    noise); ``residual_rms`` (m,); ``linearised`` (m,) marks the records answered by the batch step
    (the others were fitted one by one); ``converged`` (m,). ``R`` and ``standard_error`` are R's
    column of each, shape (m,). ``parameters`` and ``standard_errors`` are dicts of columns (m,)
    over ``names`` and A, beta and the period derived from them (A's and beta's standard errors by
    the delta method on each record's covariance of (Ac, As), NaN where a record did not converge).
    ``fitted(t)`` is one fitted curve per record, (m, len(t)), at times on the input's clock
    (``epoch``, the first stamp given, 0 for ``dt``). :meth:`estimate` gives one record as a
    :class:`JointEstimate`.

    Attributes
    ----------
    names : tuple of str
        The p fitted parameters, in the order of the columns of ``values``.
    values : ndarray, shape (m, p)
        Each record's parameters over ``names``: radians (R, Ac, As, D), rad/s (omega), 1/s (xi),
        s (tau).
    value_errors : ndarray, shape (m, p)
        Their standard errors, same units (white noise of each record's residual variance).
    residual_rms : ndarray, shape (m,)
        Root mean square of each record's residuals, radians.
    linearised : ndarray of bool, shape (m,)
        True where the batch step answered the record, False where it was fitted on its own.
    converged : ndarray of bool, shape (m,)
        Whether each record's fit converged.
    covariance_unit : ndarray, shape (m, p, p)
        Each record's covariance over ``names`` divided by its noise variance sigma^2 (the
        residuals' variance, estimated from that record).
    epoch : float
        The first stamp the fit was given, s (0 for ``dt``).

    Examples
    --------
    >>> import numpy as np, gyrograv as gg
    >>> t = np.arange(600.0)
    >>> clean = 1e-4 + 1e-2 * np.sin(2 * np.pi * t / 300 + 0.3)
    >>> batch = gg.fit_joint_linearised(clean + 1e-6 * np.random.default_rng(0).standard_normal((3, t.size)),
    ...                                 1.0, 2 * np.pi / 300)
    >>> batch.R.shape, sorted(batch.parameters) == sorted(batch.standard_errors)
    ((3,), True)
    """

    names: tuple
    values: np.ndarray
    value_errors: np.ndarray
    residual_rms: np.ndarray
    linearised: np.ndarray
    converged: np.ndarray
    covariance_unit: np.ndarray = field(repr=False)  # (m, p, p): covariance over the records' sigma^2
    epoch: float = 0.0

    def column(self, name: str) -> np.ndarray:
        """The parameter ``name`` (one of ``names``) over the records, shape (m,)."""
        return self.values[:, self.names.index(name)]

    @property
    def R(self) -> np.ndarray:
        """R of every record, shape (m,)."""
        return self.column("R")

    @property
    def standard_error(self) -> np.ndarray:
        """The standard error of R of every record, shape (m,)."""
        return self.value_errors[:, self.names.index("R")]

    @property
    def parameters(self) -> dict:
        """Every parameter over the records, (m,) each, those of ``names`` then A, beta and the period."""
        out = {name: self.values[:, i] for i, name in enumerate(self.names)}
        out["A"], out["beta"] = np.hypot(out["Ac"], out["As"]), np.arctan2(out["As"], out["Ac"])
        out["period"] = 2 * math.pi / out["omega"]
        return out

    @property
    def standard_errors(self) -> dict:
        """The standard errors of ``parameters``, (m,) each (class docstring)."""
        out = {name: self.value_errors[:, i] for i, name in enumerate(self.names)}
        ia, ib = self.names.index("Ac"), self.names.index("As")
        with np.errstate(invalid="ignore", divide="ignore"):
            sigma2 = out["R"] ** 2 / self.covariance_unit[:, 0, 0]   # each record's sigma^2
            sub = sigma2[:, None, None] * self.covariance_unit[:, [ia, ib]][:, :, [ia, ib]]
        sub = np.where((np.asarray(self.converged, bool) & np.all(np.isfinite(sub), axis=(1, 2)))[:, None, None],
                       sub, np.nan)
        out["A"], out["beta"] = amplitude_phase_standard_errors(self.column("Ac"), self.column("As"), sub)
        out["period"] = 2 * math.pi * out["omega"] / self.column("omega") ** 2
        return out

    def fitted(self, t) -> np.ndarray:
        """The fitted signal of every record at times ``t`` (s, on the input's clock), shape (m, len(t))."""
        t = v.evaluation_times(t) - self.epoch
        x = {name: self.column(name) for name in self.names}
        with np.errstate(over="ignore", invalid="ignore"):
            out = signal(t, x["R"], x["Ac"], x["As"], x["omega"], x.get("xi", 0.0), x.get("D", 0.0), x.get("tau", math.inf))
        return v.finite_curve(out)

    def estimate(self, i: int) -> JointEstimate:
        """Record ``i`` as a :class:`JointEstimate`."""
        x = dict(zip(self.names, self.values[i]))
        sigma2 = float(self.value_errors[i, 0] ** 2 / self.covariance_unit[i, 0, 0])  # the record's sigma^2
        covariance = sigma2 * self.covariance_unit[i]
        return JointEstimate(R=float(x["R"]), A=math.hypot(x["Ac"], x["As"]), beta=math.atan2(x["As"], x["Ac"]),
                             omega=float(x["omega"]), xi=float(x.get("xi", 0.0)), D=float(x.get("D", 0.0)),
                             tau=float(x.get("tau", math.inf)), covariance=covariance, names=self.names,
                             standard_errors=dict(zip(self.names, self.value_errors[i])),
                             residual_rms=float(self.residual_rms[i]), converged=bool(self.converged[i]),
                             message="linearised batch step" if self.linearised[i] else "fitted on its own",
                             epoch=self.epoch)

    def __repr__(self) -> str:
        from ..._display import angle, call

        return call("JointBatch", [("records", str(self.values.shape[0])), ("R", angle(self.R)),
                                   ("linearised", f"{int(self.linearised.sum())} of {self.linearised.size}")])

    def summary(self) -> str:
        """A fit report over the records: each parameter's mean (to the precision of its median standard error),
        spread and median standard error (arcseconds, rad, seconds, 1/s; white noise)."""
        from ..._display import angle, angle_pm, lines, parameters

        ses = self.standard_errors
        items = [("method", "joint fit, linearised batch"), ("records", str(self.values.shape[0])),
                 ("linearised", f"{int(self.linearised.sum())} (the rest fitted one by one)"),
                 ("R", angle_pm(self.R, ses["R"])),
                 ("standard error", angle(ses["R"]))]
        return lines(items + parameters(self.parameters, ses))
