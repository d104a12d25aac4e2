"""A base for the test-only solver plugins (registered through the same registry as real ones)."""

from aros_bench.solvers.base import OptionSpec, Solver


class FakeSolver(Solver):
    """Always available, no options; subclasses define name and solve (and maybe setup)."""

    family = "test"
    options = OptionSpec()

    def available(self):
        return True, ""

    def version(self):
        return "0"
