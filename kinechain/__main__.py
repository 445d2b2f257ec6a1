"""``python -m kinechain``: the same CLI as the ``kinechain`` console script."""

import sys

from kinechain.cli import main

sys.exit(main())
