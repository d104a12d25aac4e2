"""The command line loads the heavy stacks only for the commands that use them (issue 24 item 1).

The checks look into one fresh interpreter: in this one, other tests have loaded everything already.
"""

import json
import subprocess
import sys

import pytest
from support.paths import REPO

SOLVING = ("casadi", "pyomo", "scipy")  # the model and the compiled NLP
HEAVY = (*SOLVING, "pandas", "matplotlib", "dask")


def loaded_after(*commands: list[str]) -> list[list[str]]:
    """The HEAVY packages in sys.modules after `import aros_bench.cli.app`, then after each command."""
    script = f"""
import contextlib, io, json, sys
heavy = {HEAVY!r}
seen = lambda: sorted(name for name in heavy + ("numpy",) if name in sys.modules)
from aros_bench.cli.app import main
found = [seen()]
for argv in {[list(c) for c in commands]!r}:
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(argv) == 0, argv
    found.append(seen())
print(json.dumps(found))
"""
    command = [sys.executable, "-c", script]
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


COMMANDS = (["--help"], ["docs"], ["list", "problems"], ["table", "results/paper"])
COMMANDS += (["compare", "results/paper", "results/paper"],)


@pytest.fixture(scope="module")
def loaded() -> list[list[str]]:
    """One fresh interpreter: what the import loaded, then what each of COMMANDS added, in turn."""
    return loaded_after(*COMMANDS)


def test_importing_the_command_line_loads_no_model_and_no_numpy(loaded):
    at_import = loaded[0]
    assert not set(at_import) & set(SOLVING), at_import
    assert at_import == [], at_import  # numpy too: --help answers at once


def test_help_list_and_tables_load_no_solving_stack(loaded):
    found = loaded
    help_, docs, problems, table, compare = found[1:]
    assert help_ == [] and docs == [], (help_, docs)
    for after in (problems, table, compare):  # numpy is allowed from here on, the rest is not
        assert set(after) <= {"numpy"}, found
