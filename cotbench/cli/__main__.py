"""``python -m cotbench.cli``: the command line."""

import sys

from cotbench.cli import main

sys.exit(main())
