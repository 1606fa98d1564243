"""``python -m ancf2d``: the command line."""

import sys

from .cli import main

sys.exit(main())
