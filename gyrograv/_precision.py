"""Evaluating closed forms that cancel: raise the mpmath precision until two evaluations agree."""

from __future__ import annotations

import numpy as np

EPS = np.finfo(float).eps
"""The machine epsilon of double precision, 2**-52: the one definition the package uses."""


def until_double_accurate(evaluate, *, agree, start_dps: int, max_dps: int, failure: str):
    """Call ``evaluate(dps)`` at start_dps, 2 start_dps, ... until ``agree(previous, current)``.

    Returns the last evaluation; raises ``ValueError(failure)`` if max_dps is reached first.
    """
    dps = start_dps
    previous = evaluate(dps)
    while dps < max_dps:
        dps *= 2
        current = evaluate(dps)
        if agree(previous, current):
            return current
        previous = current
    raise ValueError(failure)  # pragma: no cover - needs cancellation of hundreds of digits
