"""``python -m symadapt.cli``: the ``symadapt`` command."""

import sys

from . import main

sys.exit(main())
