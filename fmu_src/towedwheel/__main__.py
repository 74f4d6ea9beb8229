"""``python -m towedwheel ...`` is the ``towedwheel`` command."""

import sys

from .cli import main

sys.exit(main())
