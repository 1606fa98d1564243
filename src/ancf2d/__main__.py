"""``python -m ancf2d``: the command line."""

import sys

from .cli import console

sys.exit(console())
