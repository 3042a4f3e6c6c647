"""``python -m gyrograv``: see :mod:`gyrograv.cli`."""

import sys

from .cli.command import main

sys.exit(main())
