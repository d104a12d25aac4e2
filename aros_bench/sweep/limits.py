"""How many solves a sweep may plan: a leaf, so the command line's help can quote it without loading
the harness (numpy and the models come with sweep/config.py)."""

MAX_SOLVES = 100_000  # a sweep or run planning more is refused unless forced
MAX_FORCED_SOLVES = 10_000_000  # refused even when forced: the plan is held in memory (about 1 kB a
# solve), and at a second a solve it would run for months
