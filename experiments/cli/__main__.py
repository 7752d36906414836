"""``python -m experiments.cli``: the ``stanceplan`` command line."""

import sys

from . import main

sys.exit(main())
