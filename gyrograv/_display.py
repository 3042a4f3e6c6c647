"""How results print: angles in arcseconds, batches as their spread, never raw arrays of radians."""

from __future__ import annotations

import math

import numpy as np

from .scenario import ARCSEC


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
