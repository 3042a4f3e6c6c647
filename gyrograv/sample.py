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
    """Path of the shipped sample recording (CSV: time in s, angle in arcsec).

    Returns
    -------
    importlib.resources.abc.Traversable
        The file inside the installed package; ``str()`` of it, or the object itself, opens with
        :func:`gyrograv.read_recording <gyrograv.csvfile.read_recording>`.

    Examples
    --------
    >>> import gyrograv as gg
    >>> gg.sample_path().name
    'sample_recording.csv'
    """
    return resources.files("gyrograv") / "data" / "sample_recording.csv"


def sample_parameters() -> dict:
    """The parameters that generated the shipped sample recording.

    Returns
    -------
    dict
        The scenario's fields (``"scenario"``, SI units), the seed, the sources switched on and the
        true R in arcseconds (``"true_R_arcsec"``).

    Examples
    --------
    >>> import gyrograv as gg
    >>> p = gg.sample_parameters()
    >>> p["seed"], p["true_R_arcsec"]
    (2011, 60.0)
    """
    return json.loads((resources.files("gyrograv") / "data" / "sample_recording.json").read_text())
