"""``python -m compare.cli``: the ``twofinger`` command without its console script."""

import sys

from compare.cli import main

sys.exit(main())
