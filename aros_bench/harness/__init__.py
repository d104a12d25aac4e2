"""Problems meet solvers: prepare, solve one, verify, statuses, isolated workers, sweeps, runs."""
