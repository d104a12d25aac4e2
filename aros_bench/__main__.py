"""`python -m aros_bench …` runs the same commands as `aros-bench …`."""

import sys

from .cli.app import main

sys.exit(main())
