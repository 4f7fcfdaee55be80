"""``python -m semloco.cli ...``: the ``semloco`` console script without its launcher."""

import sys

from semloco.cli import main

sys.exit(main())
