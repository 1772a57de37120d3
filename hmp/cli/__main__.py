"""``python -m hmp.cli``: the same app as the ``hmp`` console script."""

import sys

from hmp.cli import app

sys.exit(app())
