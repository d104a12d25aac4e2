"""The package's layout is its data flow: imports point one way, and the size limits hold."""

import ast
from pathlib import Path

from support.paths import REPO, TESTS

PACKAGE = REPO / "aros_bench"
# A folder may import only folders of a lower rank (and itself); the top level is the ground floor.
RANK = {"": 0, "robot": 1, "problem": 2, "models": 3, "nlp": 4, "solvers": 5, "store": 5}
RANK |= {"continuous": 6, "judge": 7, "sweep": 8, "report": 8, "cli": 9}
ENTRY_POINT = "__main__.py"  # `python -m aros_bench` starts the command line: it may import cli
# The one import across the ranks: the robot file is read with the TOML checker that scenes and
# configs use, a leaf module that imports nothing of the package but errors.
LEAF_EXCEPTION = ("robot", "problem", PACKAGE / "problem" / "tomlcheck.py")
# Beyond the ranks: a solver knows the compiled NLP and its own contract, nothing of models or scenes.
FORBIDDEN = {
    "solvers": {"robot", "problem", "models", "store", "continuous", "judge", "sweep", "report", "cli"}
}
TOP_LEVEL_MODULES = {"__init__.py", "__main__.py", "errors.py"}
MAX_LINES = 400


def imported_folders(path: Path, source: str | None = None) -> set[str]:
    """The aros_bench folders a module imports (relative or absolute), lazy imports included;
    `source` stands in for the file's text."""
    here = path.relative_to(PACKAGE).parts[:-1]
    found = set()
    text = path.read_text(encoding="utf-8") if source is None else source
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(here[: len(here) - (node.level - 1)])
                parts = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.split(".")[0] == "aros_bench":
                parts = node.module.split(".")[1:]
            else:
                continue
            if parts:
                found.add(parts[0] if parts[0] in RANK else "")
            else:  # `from . import x` at the top level, or `from .. import x`
                found.update(n.name if n.name in RANK else "" for n in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "aros_bench" and len(parts) > 1:
                    found.add(parts[1] if parts[1] in RANK else "")
    return found


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_imports_point_one_way():
    wrong = []
    for path in modules():
        if path.relative_to(PACKAGE) == Path(ENTRY_POINT):
            continue
        folder = path.relative_to(PACKAGE).parts[0] if len(path.relative_to(PACKAGE).parts) > 1 else ""
        for other in imported_folders(path) - {folder}:
            if (folder, other) == LEAF_EXCEPTION[:2]:
                continue
            if RANK[other] >= RANK[folder] or other in FORBIDDEN.get(folder, set()):
                wrong.append(f"{path.relative_to(PACKAGE)} imports {other or 'the top level'}")
    assert not wrong
    assert imported_folders(LEAF_EXCEPTION[2]) <= {""}, "the TOML checker must stay a leaf"
    crossing = [
        line.strip()
        for path in (PACKAGE / "robot").glob("*.py")
        for line in path.read_text().splitlines()
        if "..problem" in line and "import" in line
    ]
    assert all(line.startswith("from ..problem.tomlcheck import") for line in crossing), crossing


def test_the_checker_sees_a_wrong_import():
    """The rule above is not vacuous: a solver module importing a scene is caught."""
    source = "from ..problem.scene import Scene\nfrom aros_bench.sweep import runner\n"
    assert imported_folders(PACKAGE / "solvers" / "probe.py", source) == {"problem", "sweep"}


def test_at_most_three_top_level_modules_and_short_files():
    top = {p.name for p in PACKAGE.glob("*.py")}
    assert top <= TOP_LEVEL_MODULES
    long = [
        f"{p.relative_to(PACKAGE)}: {n}"
        for p in modules()
        if (n := len(p.read_text().splitlines())) > MAX_LINES
    ]
    assert not long


def test_the_ranks_in_the_docs_are_these_ranks():
    """docs/harness.md's layout table names every room with the rank this test enforces."""
    import re

    docs = (PACKAGE.parent / "docs" / "harness.md").read_text(encoding="utf-8")
    documented = {
        ("" if room == "top level" else room.strip("`/")): int(rank)
        for rank, room in re.findall(r"^\| (\d+) \| (top level|`\w+/`) \|", docs, flags=re.MULTILINE)
    }
    assert documented == RANK
    rooms = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert rooms == set(RANK) - {""}, "every room of the package has a rank, and every rank a room"


def private_imports(path: Path, source: str | None = None) -> list[str]:
    """The private names (one leading underscore) a module takes from another module of the package
    with `from X import _name`, lazy imports included; `source` stands in for the file's text."""
    text = path.read_text(encoding="utf-8") if source is None else source
    found = []
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, ast.ImportFrom):
            continue
        ours = node.level > 0 or (node.module or "").split(".")[0] == "aros_bench"
        private = [a.name for a in node.names if a.name.startswith("_") and not a.name.startswith("__")]
        if ours and private:
            found += [f"{'.' * node.level}{node.module or ''} {name}" for name in private]
    return found


def test_no_module_imports_another_modules_private_names():
    """A leading underscore means "this module's own": another module that needs it gets a public name."""
    wrong = [f"{p.relative_to(PACKAGE)}: from {found}" for p in modules() for found in private_imports(p)]
    assert not wrong


def test_the_private_import_check_sees_a_planted_one():
    source = (
        "from .tables import FORMATS, _markdown_grid\n"
        "def f():\n    from aros_bench.report.cells import _within\n"
        "from . import __version__\nfrom os.path import _joinrealpath\n"
    )
    found = private_imports(PACKAGE / "report" / "probe.py", source)
    assert found == [".tables _markdown_grid", "aros_bench.report.cells _within"]


def module_name(path: Path) -> str:
    """aros_bench/report/tables.py → aros_bench.report.tables (a package: its folder's name)."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, known: set[str], source: str | None = None) -> set[str]:
    """The modules of the package (names in `known`) a module imports, lazy imports included:
    `from .x import y` imports x, or x.y when y is a module itself."""
    package = module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    text = path.read_text(encoding="utf-8") if source is None else source
    found = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - (node.level - 1)] if node.level else []
            target = ".".join([*base, *(node.module.split(".") if node.module else [])])
            for alias in node.names:
                found.add(f"{target}.{alias.name}" if f"{target}.{alias.name}" in known else target)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return found & known - {module_name(path)}


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The circles of an import graph: each strongly connected set of two or more modules, sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(node: str) -> None:  # Tarjan's algorithm
        index[node] = low[node] = len(index)
        stack.append(node)
        for other in sorted(graph.get(node, ())):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(found)


def room_graph(room: str, sources: dict[Path, str | None]) -> dict[str, set[str]]:
    """Who imports whom among the modules of one room (its subfolders included)."""
    known = {module_name(p) for p in sources}
    prefix = f"aros_bench.{room}"
    inside = {name for name in known if name == prefix or name.startswith(prefix + ".")}
    return {
        module_name(p): imported_modules(p, known, text) & inside
        for p, text in sources.items()
        if module_name(p) in inside
    }


def test_no_room_has_an_import_circle():
    """Inside a room, imports form no circle, lazy ones included: a module that needs another's
    helper and is needed by it means one of them holds what belongs to a third."""
    sources: dict[Path, str | None] = dict.fromkeys(modules())
    circles = {room: import_cycles(room_graph(room, sources)) for room in RANK if room}
    assert not {room: found for room, found in circles.items() if found}


def test_the_circle_check_sees_a_planted_one():
    planted: dict[Path, str | None] = {
        PACKAGE / "report" / "__init__.py": "",
        PACKAGE / "report" / "probe_a.py": "from .probe_b import helper\n",
        PACKAGE / "report" / "probe_b.py": "def helper():\n    from . import probe_c\n",
        PACKAGE / "report" / "probe_c.py": "import aros_bench.report.probe_a\nfrom ..judge import status\n",
        PACKAGE / "report" / "probe_d.py": "from .probe_a import helper\n",
    }
    graph = room_graph("report", planted)
    assert graph["aros_bench.report.probe_c"] == {"aros_bench.report.probe_a"}
    names = ["aros_bench.report.probe_a", "aros_bench.report.probe_b", "aros_bench.report.probe_c"]
    assert import_cycles(graph) == [names]


# ------------------------------------------------------------------------------------------- tests/
SUPPORT = "support"  # tests/support: what test modules share besides conftest.py's fixtures


def names_of_test_modules(root: Path = TESTS) -> set[str]:
    """The names a test module or a conftest.py would be imported by (tests/ has no packages but
    support/, so each is known by its file's stem)."""
    return {p.stem for p in root.rglob("*.py") if p.stem == "conftest" or p.stem.startswith("test_")}


def imported_test_modules(path: Path, known: set[str], source: str | None = None) -> list[str]:
    """The test modules (or conftest.py) a file under tests/ imports, lazy imports included;
    `source` stands in for the file's text."""
    text = path.read_text(encoding="utf-8") if source is None else source
    found = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names = [node.module.split(".")[0]]
        elif isinstance(node, ast.Import):
            names = [alias.name.split(".")[0] for alias in node.names]
        else:
            continue
        found += [name for name in names if name in known]
    return found


def test_no_test_module_imports_another():
    """A test module takes what it shares from tests/support or a fixture, never from another test
    module: each stays runnable alone, and moving one breaks no other."""
    known = names_of_test_modules()
    wrong = [
        f"{p.relative_to(TESTS)}: imports {name}"
        for p in sorted(TESTS.rglob("*.py"))
        for name in imported_test_modules(p, known)
    ]
    assert not wrong
    assert (TESTS / SUPPORT / "__init__.py").is_file()


def test_the_test_import_check_sees_a_planted_one():
    source = (
        "from test_tables import record\nimport conftest, json\n"
        "def f():\n    from test_models import PAPER_M\n"
        "from support.records import record\nfrom . import helper\n"
    )
    known = {"test_tables", "test_models", "conftest"}
    assert imported_test_modules(TESTS / "probe.py", known, source) == [
        "test_tables",
        "conftest",
        "test_models",
    ]
