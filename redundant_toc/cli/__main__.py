"""``python -m redundant_toc.cli``: the command line."""

import sys

from .run import main

sys.exit(main())
