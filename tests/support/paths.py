"""Where the repository is, whatever folder of tests/ a module sits in."""

from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]
REPO = TESTS.parent
