"""``python -m kinechain``: the same CLI as the ``kinechain`` console script."""

import sys

from .cli import main

sys.exit(main())
