"""``python -m discwalker.cli``: the ``discwalker`` command."""

import sys

from . import main

sys.exit(main())
