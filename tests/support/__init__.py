"""What the test modules share besides fixtures (tests/conftest.py holds those): the one CLI driver
and its bad-input check (cli), synthetic records (records), the paper's numbers (paper), HS071 as
the package builds it (hs071), scene files and run folders a test makes (scenes, runs), test-only
solver plugins (fake_solvers, dask_preload), a second forward kinematics (reference_fk), random
postures (postures), where the repository is (paths), and the waits of the tests that signal a
command (interruptible).

A test module imports from here, never from another test module (tests/package/test_layering.py
checks it). `support` is importable because [tool.pytest.ini_options] puts tests/ on sys.path."""
