"""``python -m pwmrect`` = the ``pwmrect`` command line."""

import sys

from .cli import main

sys.exit(main())
