"""How results print: angles in arcseconds, batches as their spread, never raw arrays of radians."""

from __future__ import annotations

import math

import numpy as np

from .units import ARCSEC


def angle(x, digits: int = 4) -> str:
    """An angle (rad) in arcseconds; a batch as its mean and spread over records."""
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return "n/a" if not math.isfinite(v) else f"{v / ARCSEC:.{digits}g}''"
    if a.size == 0:
        return "(no records)"
    return (f"mean {np.nanmean(a) / ARCSEC:.{digits}g}'', sd {np.nanstd(a) / ARCSEC:.2g}'' "
            f"over {a.size} records")


def number(x, unit: str = "", digits: int = 6) -> str:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return "n/a" if not math.isfinite(v) else f"{v:.{digits}g}{unit}"
    return f"mean {np.nanmean(a):.{digits}g}{unit}, sd {np.nanstd(a):.2g}{unit} over {a.size} records"


def call(name: str, items) -> str:
    """``Name(key=value, ...)`` from (key, already formatted text) pairs."""
    return f"{name}(" + ", ".join(f"{k}={v}" for k, v in items) + ")"


def lines(items) -> str:
    """One ``key   value`` line per pair, aligned."""
    return "\n".join(f"{k:<17} {v}" for k, v in items)


def to_uncertainty(value: float, se: float) -> str:
    """``value`` printed to the decimal of the leading digit of its standard error ``se`` (no exponent).

    A Monte Carlo statistic printed so carries no digit that another run, or another processor's
    last bits, could change more than its own uncertainty allows: 0.967 with an SE of 0.048 prints
    as 0.97, 16.4 with an SE of 0.8 as 16.4, 311 with an SE of 16 as 310.
    """
    if not math.isfinite(value):
        return "n/a"
    if not (math.isfinite(se) and se > 0):
        return significant(value, 3)
    return _to_decimals(value, -math.floor(math.log10(se)))


def significant(value: float, digits: int = 2) -> str:
    """``value`` to ``digits`` significant digits, without an exponent (311.46 -> 310, 0.0551 -> 0.055)."""
    if not math.isfinite(value):
        return "n/a"
    if value == 0:
        return "0"
    decimals = digits - 1 - math.floor(math.log10(abs(value)))
    if abs(round(value, decimals)) >= 10.0 ** (digits - decimals):  # 9.96 rounds up to 10: one decimal fewer
        decimals -= 1
    return _to_decimals(value, decimals)


def _to_decimals(value: float, decimals: int) -> str:
    if decimals > 0:
        return f"{value:.{decimals}f}"
    quantum = 10.0 ** (-decimals)
    return f"{round(value / quantum) * quantum:.0f}"

def to_precision(value, se, digits: int = 6) -> str:
    """``value`` with enough digits that its rounding error stays below a tenth of ``se``.

    The last digit printed is at the power of ten q with q <= se/5, so that the rounding error,
    at most q/2, is at most se/10; no more digits than that are printed (they would be noise).
    Without a usable standard error (NaN, inf, zero or negative) ``digits`` significant digits
    are printed. Not finite: ``"n/a"``.
    """
    v = float(value)
    if not math.isfinite(v):
        return "n/a"
    s = float(se) if se is not None else math.nan
    if not (math.isfinite(s) and s > 0):
        return f"{v:.{digits}g}"
    place = math.floor(math.log10(s / 5.0))        # the power of ten of the last digit
    if abs(v) < 1e15 and (abs(v) >= 1e-4 or v == 0) and place >= -20:  # fixed point reads best
        if place >= 0:
            return f"{round(v / 10.0 ** place) * 10.0 ** place:.0f}"
        return f"{v:.{-place}f}"
    magnitude = math.floor(math.log10(abs(v))) if v != 0 else place
    kept = magnitude - place + 1                    # significant digits kept
    if kept < 1:                             # the value is below the last place: it rounds to 0 or +/-q
        q = 10.0 ** place
        r = round(v / q) * q
        return f"{r:.0f}" if place >= 0 and abs(r) < 1e16 else (f"{r:.{-place}f}" if -place <= 20 else f"{r:.1g}")
    rounded = float(f"{v:.{min(kept, 17) - 1}e}")
    if rounded != 0 and math.floor(math.log10(abs(rounded))) > magnitude:
        # rounding carried into a new leading digit (9.68e-05 to 1e-04): one more significant digit keeps
        # the last one at the same place ("0.00010", not "0.0001", whose last digit would be ten times coarser)
        kept += 1
        v = rounded
    text = f"{v:#.{min(kept, 17)}g}"
    mantissa, e, exponent = text.partition("e")
    return mantissa.rstrip(".") + e + exponent


def measured(value, se, unit: str = "", scale: float = 1.0, *, se_digits: int = 2) -> str:
    """``"value +/- se unit"`` in units of ``scale`` (value to its precision, :func:`to_precision`); a unit
    written without a space (``''``) follows both numbers."""
    v, s = float(value) / scale, float(se) / scale
    shown = "n/a" if not math.isfinite(s) else f"{s:.{se_digits}g}"
    first = unit if unit and not unit.startswith(" ") and math.isfinite(v) else ""
    return f"{to_precision(v, s)}{first} +/- {shown}{unit}"


def angle_pm(x, se) -> str:
    """An angle (rad) and its standard error in arcseconds, the angle to its precision; a batch as
    its mean (to the precision of the median standard error) and spread, with that median."""
    a, s = np.asarray(x, dtype=float), np.asarray(se, dtype=float)
    if a.ndim == 0:
        return measured(float(a), float(s) if s.ndim == 0 else math.nan, "''", ARCSEC)
    if a.size == 0:
        return "(no records)"
    typical = float(np.nanmedian(s)) if s.size and np.isfinite(s).any() else math.nan
    return (f"mean {to_precision(np.nanmean(a) / ARCSEC, typical / ARCSEC)}'', sd {np.nanstd(a) / ARCSEC:.2g}'' "
            f"over {a.size} records, median standard error {angle(typical, 2)}")


UNITS = {"R": "''", "Ac": "''", "As": "''", "A": "''", "D": "''", "H3s": "''", "H3c": "''", "phi": "''",
         "dphi": "''/s", "omega": " rad/s", "xi": " 1/s", "tau": " s", "period": " s", "beta": " rad", "q": ""}
"""How each parameter of a result prints: arcseconds (``''``) for angles, and the rest in their SI units."""


def parameter(name: str, value, se) -> tuple[str, str]:
    """One ``(label, "value +/- se unit")`` line of a fit report, in the unit :data:`UNITS` gives ``name``
    (arcseconds for angles; the drift rate ``r`` in ''/h); a batch (arrays) as its mean to the precision of
    the median standard error, its spread, and that median."""
    unit = UNITS.get(name, "")
    scale = ARCSEC if unit.startswith("''") else 1.0
    label = name
    a, s = np.asarray(value, dtype=float), np.asarray(se, dtype=float)
    if name == "r":   # rad/s, read as arcseconds an hour
        label, unit, scale, a, s = "r (drift)", "''/h", ARCSEC, a * 3600, s * 3600
    if a.ndim == 0:
        return label, measured(float(a), float(s) if s.ndim == 0 else math.nan, unit, scale)
    if a.size == 0:
        return label, "(no records)"
    typical = float(np.nanmedian(s)) / scale if s.size and np.isfinite(s).any() else math.nan
    space = "" if unit.startswith("''") or not unit else " "
    u = unit.strip()
    return label, (f"mean {to_precision(np.nanmean(a) / scale, typical)}{space}{u}, sd {np.nanstd(a) / scale:.2g}"
                   f"{space}{u} over {a.size} records, median standard error "
                   + ("n/a" if not math.isfinite(typical) else f"{typical:.2g}{space}{u}"))


def parameters(values: dict, errors: dict, skip=("R",)) -> list:
    """The fit report's lines of every parameter in ``values`` but those in ``skip``, each with its
    standard error from ``errors`` (NaN, printed n/a, where it has none)."""
    return [parameter(k, x, errors.get(k, math.nan)) for k, x in values.items() if k not in skip]
