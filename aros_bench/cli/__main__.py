"""`python -m aros_bench.cli …` runs the command line too."""

from .app import run

run()
