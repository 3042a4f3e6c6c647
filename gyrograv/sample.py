"""The sample recording shipped with the package.

``gyrograv/data/sample_recording.csv`` is three and a half precession periods of the nominal
scenario (all five error sources, 2 arcsec of noise, seed 2011), in arcseconds;
``sample_recording.json`` holds the parameters. The code that generated both is book tooling,
:func:`gyrobook.sample.make_sample`, and the tests check the shipped files against it.
"""

from __future__ import annotations

import json
from importlib import resources

__all__ = ["sample_path", "sample_parameters"]


def sample_path():
    """Path of the shipped sample recording (CSV: time in s, angle in arcsec)."""
    return resources.files("gyrograv") / "data" / "sample_recording.csv"


def sample_parameters() -> dict:
    """The parameters that generated the shipped sample recording."""
    return json.loads((resources.files("gyrograv") / "data" / "sample_recording.json").read_text())
