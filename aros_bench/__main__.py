"""`python -m aros_bench …` runs the same commands as `aros-bench …`."""

from .cli.app import run

run()
