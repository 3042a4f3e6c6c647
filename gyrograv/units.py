"""Units: the API works in radians and seconds; this module holds the conversions a reader needs.

:data:`ARCSEC` is one arcsecond in radians: ``angle_rad = angle_arcsec * ARCSEC``. Figures and
reports print arcseconds (``angle_rad / ARCSEC``), as instrument users read them.
"""

import math

__all__ = ["ARCSEC"]

ARCSEC = math.pi / (180 * 3600)
"""One arcsecond in radians."""
