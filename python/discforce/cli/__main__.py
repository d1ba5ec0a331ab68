"""``python -m discforce.cli``: the same entry point as the ``discforce`` command."""

import sys

from discforce.cli import main

sys.exit(main())
