"""The reversal-point method on turning-point readings, as a gyro-theodolite observer writes them.

An observer of a pendulous gyro (the Wild GAK1 of Williams & Belling 1967, Logan 1986) tracks
the gyro mark and writes down the horizontal-circle reading at each reversal (turning) point,
left and right in turn, in sexagesimal (``179.01.56`` or ``179°01'56"``), often without times.
This module reads such a list (:func:`read_turning_points`) and reduces it (the readings are
a_0, a_1, ..., a_{n-1} in time order):

**Three-point Schuler means** N_k = (a_k + 2 a_{k+1} + a_{k+2}) / 4 of every consecutive triple
(:func:`schuler_means`). For a swing a_k = R + (-1)^k E_k about a fixed equilibrium R, the
error of N_k is (-1)^k (E_k - 2 E_{k+1} + E_{k+2}) / 4: nil for an envelope E that falls
linearly, (1 - q)^2 / 4 of the amplitude for one that falls geometrically by q per half-swing.

**Schuler's multi-point weights** (:func:`fit_schuler`). The mean of the K = n - 2 Schuler means
is one weighted mean of the readings,

    R-hat = (a_0 + 3 a_1 + 4 a_2 + ... + 4 a_{n-3} + 3 a_{n-2} + a_{n-1}) / (4 (n - 2)),

the formula that the KT 1 report of the Bergakademie Freiberg (eq. 31b, §3.1.1) gives as
Schuler's (Schuler's own derivation is cited there; Schuler and Wolf reach it by least squares).

**The damped turning-point model** a_k = R + (-1)^k A q^k + e_k (:func:`fit_damped`), fitted by
least squares: for a fixed q it is linear in R and A, so the residual sum of squares is
profiled over q alone (a grid, then Brent's method), and the covariance of (R, A, q) is
s^2 (J'J)^-1 with s^2 = RSS / (n - 3).

**Standard errors.** Each reduction is (to first order) a weighted sum c'a of the readings, so
its variance is c' Cov(e) c: the weights carry the sharing of readings between neighbouring
means. Under independent reading errors of equal variance the Schuler route's standard error is
that of ``gyrograv.classical.band_mean_standard_error`` (the scatter of the means measured in their
own correlation metric, K - 2 degrees of freedom) and the damped model's is its least-squares
one (n - 3 degrees of freedom). Real runs need not have independent errors: the equilibrium
itself may move (the "high-low" pattern of Williams & Belling), and the swing need not shrink
geometrically. So every result also tests its residuals for whiteness (Ljung-Box at level
:data:`WHITENESS_ALPHA`: for the Schuler route, the scatter of the means about a level and an
alternation, whitened by the means' own covariance; for the damped model, its residuals), and
where they are not white it reports instead sqrt(c' Sigma c), with Sigma the Bartlett-weighted
(Newey-West) long-run covariance of the residuals over round(sqrt(n)) lags (for the Schuler
route: of the deviations of the means from their mean, whose weights c are 1/K), and says so in
a warning. That standard error follows the residuals' actual correlation at the frequency that
matters for a mean (a slowly wandering level adds to it, an alternating misfit of the swing
cancels in it); measured on twenty points it is itself uncertain and tends to be too small.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .classical import band_matrix
from ..result import Result
from ..units import ARCSEC

__all__ = ["TurningPointReadings", "TurningPointEstimate", "parse_angle", "format_dms", "read_turning_points",
           "schuler_means", "multipoint_weights", "fit_schuler", "fit_damped", "data_path", "read_printed_table",
           "simulate_readings", "UNITS", "WHITENESS_ALPHA"]

UNITS = {"rad": 1.0, "deg": math.pi / 180.0, "arcmin": math.pi / (180.0 * 60.0), "arcsec": ARCSEC}
"""Units of a decimal reading, in radians each (sexagesimal readings need none)."""

WHITENESS_ALPHA = 0.05
"""Ljung-Box level below which the residuals are taken as correlated (module docstring)."""

_DOT = re.compile(r"^([+-]?)(\d+)\.(\d{1,2})\.(\d{1,2}(?:\.\d*)?)$")
_DMS = re.compile(r"^([+-]?)(\d+)\s*[°º]\s*(?:(\d{1,2})\s*['′’]\s*)?(?:(\d{1,2}(?:\.\d*)?)\s*(?:\"|″|''|”)\s*)?$")
_DECIMAL = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$", re.IGNORECASE)
_CLOCK = re.compile(r"^(\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?$")
_SIDES = {"l": "L", "left": "L", "r": "R", "right": "R"}
_HEADERS = {"reading": "reading", "angle": "reading", "value": "reading", "side": "side", "time": "time",
            "t": "time", "index": None, "n": None, "no": None, "k": None, "number": None}


def parse_angle(text: str, units: str | None = None) -> float:
    """One reading in radians: ``D.MM.SS`` (``179.01.56``), ``D°M'S"`` (``179°01'56"``, seconds may
    have decimals, ``′ ″`` accepted), or a decimal number in ``units``.

    Raises ``ValueError`` for a malformed reading, minutes or seconds of 60 or more, or a decimal
    reading without ``units`` (``179.0156`` could be degrees or D.MMSS: the caller must say).

    Parameters
    ----------
    text : str
        The reading.
    units : str, optional
        ``deg``, ``arcmin``, ``arcsec`` or ``rad``, for a decimal reading.

    Returns
    -------
    float
        Radians.

    Examples
    --------
    >>> import math
    >>> from gyrograv.estimators.reversal import parse_angle
    >>> round(math.degrees(parse_angle("179.01.56")), 6), round(math.degrees(parse_angle("1.5", "deg")), 6)
    (179.032222, 1.5)
    """
    s = str(text).strip()
    if units is not None and units not in UNITS:
        raise ValueError(f"units must be one of {sorted(UNITS)}, got {units!r}")
    m = _DOT.match(s) or _DMS.match(s)
    if m:
        sign, d, mm, ss = m.groups()
        minutes, seconds = int(mm or 0), float(ss or 0)
        if minutes >= 60:
            raise ValueError(f"reading {s!r}: minutes {minutes} must be below 60")
        if seconds >= 60:
            raise ValueError(f"reading {s!r}: seconds {ss} must be below 60")
        value = (int(d) + minutes / 60 + seconds / 3600) * math.pi / 180
        return -value if sign == "-" else value
    if _DECIMAL.match(s):
        if units is None:
            raise ValueError(f"reading {s!r} is a decimal number: give its units (deg, arcmin, arcsec, rad), or write it "
                             "D.MM.SS or D°M'S\"")
        return float(s) * UNITS[units]
    raise ValueError(f"reading {s!r} is not an angle (D.MM.SS, D°M'S\" or a decimal number)")


def format_dms(angle: float, digits: int = 1) -> str:
    """An angle (rad) as ``D°MM'SS.s"``, reduced to [0°, 360°); ``digits`` decimals of a second.

    Parameters
    ----------
    angle : float
        Radians.
    digits : int
        Decimals of a second.

    Returns
    -------
    str

    Examples
    --------
    >>> import math
    >>> from gyrograv.estimators.reversal import format_dms
    >>> print(format_dms(math.radians(179 + 1 / 60 + 56 / 3600)))
    179°01'56.0"
    """
    if not math.isfinite(angle):
        return "n/a"
    total = round((math.degrees(angle) % 360.0) * 3600, digits)
    if total >= 360 * 3600:
        total -= 360 * 3600
    d, rest = divmod(total, 3600)
    m, s = divmod(rest, 60)
    width = 3 + digits if digits > 0 else 2
    return f"{int(d)}°{int(m):02d}'{s:0{width}.{digits}f}\""


@dataclass(frozen=True)
class TurningPointReadings:
    """Turning-point readings in time order.

    Attributes
    ----------
    readings : numpy.ndarray
        Radians, unwrapped so that consecutive readings differ by less than 180° (a run across
        0°/360° stays continuous).
    sides : tuple of str or None
        ``"L"``/``"R"`` of each reading as written, or None when the file had no side column.
    times : numpy.ndarray or None
        Seconds (clock times ``hh:mm:ss`` are seconds after midnight), or None.
    lines : tuple of int
        The line of the file each reading came from.
    source : str
        Where they were read from.

    Examples
    --------
    >>> import gyrograv as gg
    >>> readings = gg.read_turning_points("179.01.56\\n178.58.10\\n179.01.40\\n")
    >>> len(readings.readings), readings.sides, readings.source
    (3, None, '<text>')
    """

    readings: np.ndarray
    sides: tuple | None = None
    times: np.ndarray | None = None
    lines: tuple = ()
    source: str = ""

    def __len__(self):
        return int(self.readings.size)


def _time(text, line):
    s = text.strip()
    m = _CLOCK.match(s)
    if m:
        h, mi, se = int(m.group(1)), int(m.group(2)), float(m.group(3) or 0)
        if mi >= 60 or se >= 60:
            raise ValueError(f"line {line}: time {s!r} has minutes or seconds of 60 or more")
        return 3600 * h + 60 * mi + se
    try:
        value = float(s)
    except ValueError:
        raise ValueError(f"line {line}: time {s!r} is neither seconds nor hh:mm:ss") from None
    if not math.isfinite(value):
        raise ValueError(f"line {line}: time {s!r} is not finite")
    return value


def _split(line, delimiter):
    return [f.strip() for f in (line.split() if delimiter is None else line.split(delimiter))]


def read_turning_points(source, *, units: str | None = None, encoding: str = "utf-8",
                        name: str | None = None) -> TurningPointReadings:
    """Read turning-point readings: one a line, in time order, optionally with a time and a side column.

    Parameters
    ----------
    source : path or str
        A file, or (when it contains a newline) the text itself.
    units : str, optional
        Units of decimal readings (``deg``, ``arcmin``, ``arcsec``, ``rad``); sexagesimal readings
        (``179.01.56``, ``179°01'56"``) need none.
    encoding : str
        Of the file.
    name : str, optional
        What messages call the source (default: the path, or ``<text>``).

    Returns
    -------
    TurningPointReadings

    Notes
    -----
    Lines that are empty or start with ``#`` are skipped. Columns are split at commas,
    semicolons or tabs (the first of them found in the first data line), else at whitespace. A
    header row names them (``reading``/``angle``, ``side``, ``time``, ``index``); without one a
    line holds a reading, optionally a side (``L``/``R``/``left``/``right``) and a time
    (seconds or ``hh:mm:ss``), told apart by their form.

    Raises
    ------
    ValueError
        With the line number: a malformed angle (minutes or seconds of 60 or more), a line with
        a different number of fields, sides that do not alternate, readings that do not swing
        from one side to the other and back, times that do not increase; and for fewer than
        three readings.

    Examples
    --------
    The Williams & Belling (1967) readings shipped with the package:

    >>> import gyrograv as gg
    >>> from gyrograv.estimators.reversal import data_path
    >>> readings = gg.read_turning_points(data_path())
    >>> len(readings.readings), readings.sides[:2]
    (20, ('L', 'R'))
    """
    text, found = _text(source, encoding)
    name = found if name is None else str(name)
    rows = _data_rows(text, name)
    delimiter = next((d for d in (",", ";", "\t") if d in rows[0][1]), None)
    header = _header_roles(rows[0], delimiter, name)
    if header is not None:
        rows = rows[1:]
    readings, sides, times, lines = _columns(rows, delimiter, header, units, name)
    if len(readings) < 3:
        raise ValueError(f"{name}: {len(readings)} reading(s); the reversal-point method needs at least three")
    a = np.unwrap(np.array(readings), period=2 * math.pi)
    _check_swing(a, lines, name)
    _check_sides(sides, lines, name)
    t = _increasing_times(times, lines, name)
    return TurningPointReadings(a, tuple(sides) if sides else None, t, tuple(lines), name)


def _data_rows(text, name):
    """(line number, stripped line) of each line that is not empty or a ``#`` comment; refused when none is."""
    rows = [(i, raw.strip()) for i, raw in enumerate(text.splitlines(), start=1)]
    rows = [(i, s) for i, s in rows if s and not s.startswith("#")]
    if not rows:
        raise ValueError(f"{name}: no readings (every line is empty or a comment)")
    return rows


def _header_roles(row, delimiter, name):
    """The roles the header row names (reading, side, time, index), or None when the first data
    line ``row`` holds a reading and so is no header."""
    number, first = row
    fields0 = _split(first, delimiter)
    if any(_is_reading(f) for f in fields0):
        return None
    names = [f.lower() for f in fields0]
    unknown = [f for f in names if f not in _HEADERS]
    if unknown:
        raise ValueError(f"{name}: line {number}: unknown column(s) {unknown} (a header names reading, side, "
                         "time, index), or the line holds no reading")
    header = [_HEADERS[f] for f in names]
    if header.count("reading") != 1 or header.count("side") > 1 or header.count("time") > 1:
        raise ValueError(f"{name}: line {number}: the header must name one reading column, at most one side "
                         "and one time column")
    return header


def _columns(rows, delimiter, header, units, name):
    """(readings in rad, sides, times in s, line numbers) of the data rows, every row as wide as the first."""
    readings, sides, times, lines = [], [], [], []
    width = None
    for line, s in rows:
        fields = _split(s, delimiter)
        if width is None:
            width = len(fields)
            roles = _first_roles(fields, header, line, name)
        elif len(fields) != width:
            raise ValueError(f"{name}: line {line}: {len(fields)} fields, the lines before have {width}")
        for role, f in zip(roles, fields):
            if role == "reading":
                readings.append(_reading(f, units, name, line))
            elif role == "side":
                sides.append(_side(f, name, line))
            elif role == "time":
                times.append(_time(f, line))
        lines.append(line)
    return readings, sides, times, lines


def _first_roles(fields, header, line, name):
    """The role of each column: the header's (the first data line as wide as it), or told from the line's form."""
    if header is None:
        return _roles(fields, line)
    if len(fields) != len(header):
        raise ValueError(f"{name}: line {line}: {len(fields)} fields, the header names {len(header)}")
    return header


def _reading(f, units, name, line):
    try:
        return parse_angle(f, units)
    except ValueError as exc:
        raise ValueError(f"{name}: line {line}: {exc}") from None


def _side(f, name, line):
    side = _SIDES.get(f.lower())
    if side is None:
        raise ValueError(f"{name}: line {line}: side {f!r} is not L or R")
    return side


def _check_sides(sides, lines, name):
    """Refuse sides (when written) that do not alternate."""
    for k in range(1, len(sides)):
        if sides[k] == sides[k - 1]:
            raise ValueError(f"{name}: line {lines[k]}: side {sides[k]} follows {sides[k - 1]}: the sides must alternate "
                             "(a missed turning point would pair the wrong readings)")
    # (alternating sides on a zigzag of readings put every L on the same extreme)


def _increasing_times(times, lines, name):
    """The times (s) as an array, refused where they do not increase; None when none were written."""
    if not times:
        return None
    t = np.array(times, dtype=float)
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise ValueError(f"{name}: line {lines[bad[0] + 1]}: time does not increase")
    return t


def _text(source, encoding):
    if isinstance(source, str) and "\n" in source:
        return source, "<text>"
    path = Path(source)
    if not path.is_file():
        raise ValueError(f"no such file: {source}")
    try:
        return path.read_text(encoding=encoding).lstrip("\ufeff"), str(source)
    except UnicodeDecodeError as exc:
        raise ValueError(f"{source}: cannot be decoded as {encoding} ({exc.reason}); give the encoding") from None


def _is_reading(f):
    return bool(_DOT.match(f) or _DMS.match(f) or (_DECIMAL.match(f) and not _CLOCK.match(f)))


def _roles(fields, line):
    """Columns of a headerless line: a side token, a clock time, and the reading (the last angle)."""
    roles = [None] * len(fields)
    for i, f in enumerate(fields):
        if f.lower() in _SIDES:
            roles[i] = "side"
        elif _CLOCK.match(f):
            roles[i] = "time"
    angles = [i for i, f in enumerate(fields) if roles[i] is None]
    plain = len(angles) == 2 and bool(_DECIMAL.match(fields[angles[0]]))  # a numeric time before the reading
    if (not angles or len(angles) > 2 or (len(angles) == 2 and not plain) or not all(_is_reading(fields[i]) for i in angles)
            or roles.count("side") > 1 or roles.count("time") > 1):
        raise ValueError(f"line {line}: cannot tell the columns of {fields!r}; expected a reading, optionally a side "
                         "(L/R) and a time, or a header row")
    if len(angles) == 2:  # a numeric time then the reading
        if roles.count("time"):
            raise ValueError(f"line {line}: two readings and a time in {fields!r}")
        roles[angles[0]] = "time"
    roles[angles[-1]] = "reading"
    return roles


def _check_swing(a, lines, name):
    """Consecutive readings must zigzag: each a turning point on the other side from the last."""
    d = np.diff(a)
    zero = np.flatnonzero(d == 0)
    if zero.size:
        raise ValueError(f"{name}: line {lines[zero[0] + 1]}: reading equals the one before; turning points alternate "
                         "from one side of the swing to the other")
    same = np.flatnonzero(np.sign(d[1:]) == np.sign(d[:-1]))
    if same.size:
        k = same[0] + 2
        raise ValueError(f"{name}: line {lines[k]}: readings do not alternate (this one continues the motion of the last "
                         "two instead of turning back): a turning point is missing or out of order")


def schuler_means(readings) -> np.ndarray:
    """N_k = (a_k + 2 a_{k+1} + a_{k+2}) / 4 of every consecutive triple (n - 2 of them).

    Parameters
    ----------
    readings : array_like, (n,)
        Turning-point readings, radians, n >= 3.

    Returns
    -------
    numpy.ndarray, (n - 2,)

    Examples
    --------
    >>> import gyrograv as gg
    >>> gg.schuler_means([1.0, 3.0, 1.0, 3.0])
    array([2., 2.])
    """
    a = _readings(readings, 3)
    return (a[:-2] + 2 * a[1:-1] + a[2:]) / 4


def multipoint_weights(n: int) -> np.ndarray:
    """Schuler's weights (1, 3, 4, ..., 4, 3, 1) / (4 (n - 2)) of n >= 4 readings (n = 3: (1, 2, 1) / 4).

    Parameters
    ----------
    n : int
        Number of readings, >= 3.

    Returns
    -------
    numpy.ndarray, (n,)

    Examples
    --------
    >>> from gyrograv.estimators.reversal import multipoint_weights
    >>> multipoint_weights(5) * 12
    array([1., 3., 4., 3., 1.])
    """
    if int(n) != n or n < 3:
        raise ValueError(f"n must be an integer >= 3, got {n!r}")
    return band_matrix(int(n) - 2).sum(axis=0) / (4 * (int(n) - 2))


@dataclass(frozen=True)
class TurningPointEstimate(Result):
    """R from turning-point readings, with an honest standard error (radians).

    Attributes
    ----------
    R, standard_error : float
        The estimate and the standard error to use: the white one, or where the residuals are
        not white the correlated one (module docstring).
    method : str
        ``"schuler"`` (the multi-point weights, the mean of the Schuler means) or ``"damped"``.
    standard_error_white, standard_error_correlated : float
        Under independent reading errors, and from the residuals' long-run covariance (NaN
        when there are too few readings: fewer than five).
    dof : int
        Degrees of freedom of the white standard error.
    weights : numpy.ndarray
        R-hat = weights . readings (to first order for the damped model).
    schuler, schuler_se : numpy.ndarray
        The three-point Schuler means and the standard error of each, on the same assumption as
        ``standard_error``: s sqrt(6) / 4 under white reading errors, else the scatter of the
        means themselves (Schuler route only; empty for the damped model).
    parameters, standard_errors : dict
        R, then the damped model's ``A`` (rad) and ``q`` (the factor per half-swing), and their
        standard errors (R's is ``standard_error``). The damped model's come from its
        least-squares covariance, scaled as R's is where the residuals are not white. The Schuler
        route fits A and q only to shape the alternation the damping leaves in its means and
        gives them no standard error (NaN): :func:`gyrograv.reversal.fit_damped` estimates them, with one.
    residuals : numpy.ndarray
        What the whiteness test looks at: the damped model's residuals (rad), or for the
        Schuler route the means' scatter about level and alternation (rad, not yet whitened).
    lag1, whiteness_p_value : float
        The lag-1 autocorrelation and Ljung-Box p-value of the (whitened) residuals.
    warnings : tuple of str

    ``converged`` is True: the Schuler route is closed form, and the damped model's search over q
    is bounded and always ends. ``fitted(t)`` raises: the readings have no times.

    Examples
    --------
    >>> import numpy as np
    >>> from gyrograv import reversal as rv
    >>> est = rv.fit_damped(rv.simulate_readings(20, rng=np.random.default_rng(0)))
    >>> list(est.parameters), list(est.standard_errors), est.converged
    (['R', 'A', 'q'], ['R', 'A', 'q'], True)
    """

    R: float
    standard_error: float
    method: str
    standard_error_white: float
    standard_error_correlated: float
    dof: int
    weights: np.ndarray
    schuler: np.ndarray = field(default_factory=lambda: np.empty(0))
    schuler_se: np.ndarray = field(default_factory=lambda: np.empty(0))
    parameters: dict = field(default_factory=dict)
    standard_errors: dict = field(default_factory=dict)
    residuals: np.ndarray = field(default_factory=lambda: np.empty(0))
    lag1: float = math.nan
    whiteness_p_value: float = math.nan
    warnings: tuple = ()

    def __post_init__(self):
        # R first in both dicts, with the standard error the result reports for it
        object.__setattr__(self, "parameters", {"R": self.R, **{k: x for k, x in self.parameters.items() if k != "R"}})
        object.__setattr__(self, "standard_errors", {"R": self.standard_error, **{
            k: self.standard_errors.get(k, math.nan) for k in self.parameters if k != "R"}})

    @property
    def converged(self) -> bool:
        """True (class docstring)."""
        return True

    @property
    def correlated(self) -> bool:
        """Whether the residuals failed the whiteness test (the standard error then allows for it)."""
        return bool(self.whiteness_p_value < WHITENESS_ALPHA)

    def fitted(self, t):
        """Not defined, at any times ``t``: the readings have no times. Raises ``ValueError``."""
        raise ValueError("turning-point readings fit no curve in time")

    def _items(self):
        items = [("method", repr(self.method)),
                 ("R", f"{format_dms(self.R, 1)} +/- {self.standard_error / ARCSEC:.2g}''"),
                 ("white SE", f"{self.standard_error_white / ARCSEC:.2g}'' ({self.dof} degrees of freedom)"),
                 ("correlated SE", f"{self.standard_error_correlated / ARCSEC:.2g}'' (long-run, lag-1 {self.lag1:.2f})"),
                 ("whiteness p", f"{self.whiteness_p_value:.2g}")]
        from .._display import parameters

        return items + parameters(self.parameters, self.standard_errors) + [("warning", w) for w in self.warnings]

    def __repr__(self) -> str:
        from .._display import call

        return call("TurningPointEstimate", self._items()[:2])

    def summary(self) -> str:
        """A readable report (R in D°M'S", standard errors in arcseconds)."""
        from .._display import lines

        return lines(self._items())


def _readings(readings, fewest):
    a = readings.readings if isinstance(readings, TurningPointReadings) else np.asarray(readings, dtype=float)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ValueError("readings must be a 1-d array of finite angles (rad)")
    if a.size < fewest:
        raise ValueError(f"readings: {a.size} given, at least {fewest} needed")
    return a


def _damped_core(a):
    """Least squares of a_k = R + (-1)^k A q^k: (R, A, q), residuals, Jacobian (a centred on its mean).

    For fixed q the model is linear in (R, A); its 2 x 2 normal equations are solved in closed
    form for a grid of q at once, and the best q refined by Brent's method between its
    neighbours on the grid.
    """
    n = a.size
    k = np.arange(n)
    alt = (-1.0) ** k
    total = float(a @ a)
    sa = float(a.sum())

    def rss(q):
        u = alt * np.asarray(q, dtype=float)[..., None] ** k
        su, suu, sua = u.sum(-1), (u * u).sum(-1), u @ a
        det = n * suu - su * su
        R = (suu * sa - su * sua) / det
        A = (n * sua - su * sa) / det
        return total - R * sa - A * sua, R, A

    grid = np.linspace(0.3, 1.2, 181)
    i = int(np.argmin(rss(grid)[0]))
    from scipy.optimize import minimize_scalar

    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    q = float(minimize_scalar(lambda x: float(rss(x)[0]), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10}).x)
    _, R, A = (float(v) for v in rss(q))
    r = a - R - alt * A * q ** k
    J = np.column_stack([np.ones(n), alt * q ** k, alt * A * k * q ** np.maximum(k - 1, 0)])
    return R, A, q, r, J


def _bartlett(n):
    """Bartlett bandwidth of the long-run covariance: round(sqrt(n)) lags (at least 2, the
    reach of the Schuler means' own correlation)."""
    return max(2, int(round(math.sqrt(n))))


def _long_run_covariance(r, p):
    """The Bartlett-weighted (Newey-West) covariance matrix of a stationary error sequence, estimated
    from its residuals ``r`` after ``p`` fitted parameters."""
    n = r.size
    L = min(_bartlett(n), n - 1)
    gamma = np.array([float(r[h:] @ r[:n - h]) / (n - p) for h in range(L + 1)])
    w = 1 - np.arange(L + 1) / (L + 1)
    lag = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :])
    return np.where(lag <= L, (w * gamma)[np.minimum(lag, L)], 0.0)


def _lag1(x):
    c = x - x.mean()
    denom = float(c @ c)
    return float(c[1:] @ c[:-1]) / denom if denom > 0 else math.nan


def _whiteness(x):
    from ..recordings.noise import ljung_box

    return ljung_box(x, max(1, min(10, x.size // 4)))


def _warning(pval, lag1, white, corr):
    return (f"the residuals are not white (Ljung-Box p = {pval:.2g}, lag-1 correlation {lag1:.2f}): the reading errors "
            f"are not independent, or the model misses a pattern, so the standard error follows the residuals' own "
            f"correlation (Bartlett-weighted, {corr / ARCSEC:.2g}'') instead of the white one ({white / ARCSEC:.2g}''); "
            "a correlation measured on a run this short is itself uncertain, and tends to be underestimated")


def fit_schuler(readings) -> TurningPointEstimate:
    """R by Schuler's multi-point weights (the mean of the three-point Schuler means).

    Needs three readings; five (three Schuler means) for a finite standard error. The white
    standard error is that of ``gyrograv.classical.band_mean_standard_error``, with the
    alternation the damping leaves in the means decaying as the damped model's q^k (a constant
    alternation leaves a pattern that the whiteness test flags at strong damping); the whiteness test and
    the correlated standard error are those of the module docstring. ``parameters`` holds the
    damped model's A and q, for reference.

    Parameters
    ----------
    readings : array_like or TurningPointReadings
        Turning-point readings in time order, radians.

    Returns
    -------
    TurningPointEstimate

    Raises
    ------
    ValueError
        Fewer than three readings, or readings that are not finite.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.reversal import simulate_readings
    >>> readings = simulate_readings(9, R=60 * gg.ARCSEC, rng=np.random.default_rng(0))
    >>> est = gg.fit_schuler(readings)
    >>> est.method, abs(est.R - 60 * gg.ARCSEC) < 3 * est.standard_error
    ('schuler', True)
    """
    a = _readings(readings, 3)
    n = a.size
    ref = float(np.mean(a))
    x = a - ref
    N = (x[:-2] + 2 * x[1:-1] + x[2:]) / 4
    c = multipoint_weights(n)
    R = float(c @ x)
    M = band_matrix(n - 2) / 4
    if n < 5:
        return TurningPointEstimate(R + ref, math.inf, "schuler", math.inf, math.nan, 0, c, N + ref,
                                    np.full(N.size, math.inf),
                                    warnings=(f"{n} readings give {n - 2} Schuler mean(s): no standard error (five readings are needed)",))
    # the scatter of the means about a level and the alternation the damping leaves in them,
    # (-1)^k A q^k (1 - q)^2 / 4 (q from the damped model), in the metric of their own covariance
    _, A, q, _, _ = _damped_core(x)
    S = M @ M.T
    G = np.linalg.inv(S)
    X = np.column_stack([np.ones(N.size), (-1.0) ** np.arange(N.size) * q ** np.arange(N.size)])
    resid = N - X @ np.linalg.solve(X.T @ G @ X, X.T @ G @ N)
    dof = N.size - 2
    s_white = math.sqrt(float(resid @ G @ resid) / dof)
    white = s_white * math.sqrt(float(c @ c))
    w = np.linalg.solve(np.linalg.cholesky(S), resid)
    pval, lag1 = _whiteness(w), _lag1(w)
    d = N - N.mean()
    cov = _long_run_covariance(d, 1)
    corr = math.sqrt(max(float(np.sum(cov)), 0.0)) / N.size
    warnings = []
    if pval < WHITENESS_ALPHA:
        se, each = corr, np.full(N.size, math.sqrt(float(d @ d) / (N.size - 1)))
        warnings.append(_warning(pval, lag1, white, corr))
    else:
        se, each = white, np.full(N.size, s_white * math.sqrt(6) / 4)
    return TurningPointEstimate(R + ref, se, "schuler", white, corr, dof, c, N + ref, each,
                                # A and q only shape the alternation here: no standard error (class docstring)
                                {"A": A, "q": q}, {"A": math.nan, "q": math.nan}, resid, lag1, pval, tuple(warnings))


def fit_damped(readings) -> TurningPointEstimate:
    """R by least squares of the damped turning-point model a_k = R + (-1)^k A q^k.

    Needs four readings (three parameters); its white standard error has n - 3 degrees of
    freedom. A is the signed half-swing at the first reading (negative when it is the lower
    side), q the factor by which the swing shrinks per half-swing.

    Parameters
    ----------
    readings : array_like or TurningPointReadings
        Turning-point readings in time order, radians.

    Returns
    -------
    TurningPointEstimate

    Raises
    ------
    ValueError
        Fewer than four readings, or readings that are not finite.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.reversal import simulate_readings
    >>> readings = simulate_readings(9, R=60 * gg.ARCSEC, rng=np.random.default_rng(0))
    >>> est = gg.fit_damped(readings)
    >>> abs(est.R - 60 * gg.ARCSEC) < 3 * est.standard_error, round(est.parameters["q"], 2)
    (True, 0.99)
    """
    a = _readings(readings, 4)
    n = a.size
    ref = float(np.mean(a))
    R, A, q, r, J = _damped_core(a - ref)
    JtJ_inv = np.linalg.inv(J.T @ J)
    s2 = float(r @ r) / (n - 3) if n > 3 else math.nan
    cov = s2 * JtJ_inv
    c = (JtJ_inv @ J.T)[0]
    white = math.sqrt(cov[0, 0]) if n > 3 else math.inf
    if n < 5:
        return TurningPointEstimate(R + ref, white, "damped", white, math.nan, n - 3, c, parameters={"A": A, "q": q},
                                    standard_errors={"A": math.sqrt(cov[1, 1]), "q": math.sqrt(cov[2, 2])}, residuals=r)
    pval, lag1 = _whiteness(r), _lag1(r)
    corr = math.sqrt(max(float(c @ _long_run_covariance(r, 3) @ c), 0.0))
    se, warnings = white, []
    if pval < WHITENESS_ALPHA:
        se = corr
        warnings.append(_warning(pval, lag1, white, corr))
    scale = se / white if white > 0 else 1.0
    return TurningPointEstimate(R + ref, se, "damped", white, corr, n - 3, c, parameters={"A": A, "q": q},
                                standard_errors={"A": math.sqrt(cov[1, 1]) * scale, "q": math.sqrt(cov[2, 2]) * scale},
                                residuals=r, lag1=lag1, whiteness_p_value=pval, warnings=tuple(warnings))


def simulate_readings(n: int, *, R: float = 0.0, A: float = math.radians(1.5), q: float = 0.99, noise_sd: float = 5 * ARCSEC,
                      correlation: float = 0.0, rng: np.random.Generator) -> np.ndarray:
    """n turning-point readings of the damped model a_k = R + (-1)^k A q^k plus a reading error (rad).

    The error is white with standard deviation ``noise_sd`` for ``correlation`` 0, else a
    stationary AR(1) sequence with that lag-1 correlation (in -1 < correlation < 1) and the same
    marginal standard deviation.

    Parameters
    ----------
    n : int
        Number of readings.
    R, A : float
        Offset and first half-swing, radians.
    q : float
        Factor per half-swing.
    noise_sd : float
        Standard deviation of the reading error, radians.
    correlation : float
        Its lag-1 correlation, in (-1, 1).
    rng : numpy.random.Generator

    Returns
    -------
    numpy.ndarray, (n,)
        Radians.

    Raises
    ------
    ValueError
        Arguments out of range.

    Examples
    --------
    >>> import numpy as np
    >>> import gyrograv as gg
    >>> from gyrograv.estimators.reversal import simulate_readings
    >>> readings = simulate_readings(9, R=60 * gg.ARCSEC, rng=np.random.default_rng(0))
    >>> readings.shape
    (9,)
    """
    if int(n) != n or n < 3:
        raise ValueError(f"n must be an integer >= 3, got {n!r}")
    if not -1 < correlation < 1:
        raise ValueError(f"correlation must lie in (-1, 1), got {correlation!r}")
    k = np.arange(int(n))
    e = rng.normal(0.0, noise_sd, int(n))
    if correlation:
        scale = math.sqrt(1 - correlation ** 2)
        for j in range(1, e.size):
            e[j] = correlation * e[j - 1] + scale * e[j]
    return R + (-1.0) ** k * A * q ** k + e


DATA = "williams-belling-1967"
"""The folder of the package's copy of the Williams & Belling (1967) run (its README gives the provenance)."""


def data_path(name: str = "turning_points.csv") -> Path:
    """A file of the package's copy of the Williams & Belling (1967) turning points (``README.md``,
    ``turning_points.csv``, ``table_as_printed.csv``), copied unchanged from the project's shared data.

    Parameters
    ----------
    name : str
        One of the three files.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> from gyrograv.estimators.reversal import data_path
    >>> data_path().name
    'turning_points.csv'
    """
    if name not in ("README.md", "turning_points.csv", "table_as_printed.csv"):
        raise ValueError(f"name must be README.md, turning_points.csv or table_as_printed.csv, got {name!r}")
    return Path(str(resources.files("gyrograv") / "data" / DATA / name))


def read_printed_table(path=None) -> dict:
    """The printed table of Williams & Belling (1967, p. 273): ``left``, ``right`` (19 entries each,
    odd positions readings, even ones printed means of their neighbours) and ``schuler_mean``
    (NaN where the text did not survive), radians.

    Parameters
    ----------
    path : path, optional
        Default: the package's ``table_as_printed.csv``.

    Returns
    -------
    dict
        Column name -> numpy.ndarray.

    Examples
    --------
    >>> from gyrograv.estimators.reversal import read_printed_table
    >>> table = read_printed_table()
    >>> sorted(table), len(table["left"])
    (['left', 'position', 'right', 'schuler_mean'], 19)
    """
    import csv

    path = data_path("table_as_printed.csv") if path is None else Path(path)
    rows = [r for r in csv.reader(path.read_text(encoding="utf-8").splitlines()) if r and not r[0].startswith("#")]
    head, body = rows[0], rows[1:]
    out = {}
    for j, column in enumerate(head):
        if column == "position":
            out[column] = np.array([int(r[j]) for r in body])
        else:
            out[column] = np.array([parse_angle(r[j]) if r[j].strip() else math.nan for r in body])
    return out
