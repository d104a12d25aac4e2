"""The project's own reference: every link resolves inside the repository, the docs ship with the
package and `aros-bench docs` prints them, and `python -m aros_bench` reaches every command."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.interruptible import WAIT_S
from support.paths import REPO

from aros_bench import docs_dir

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def tracked_files(pattern: str = "*") -> list[str]:
    """The repository's files (git ls-files; every file below it where git is not at hand)."""
    try:
        done = subprocess.run(
            ["git", "ls-files", pattern], cwd=REPO, capture_output=True, text=True, check=True
        )
        return done.stdout.split()
    except (OSError, subprocess.CalledProcessError):
        skip = (".venv", ".git", ".cache", "results/runs")
        found = [p.relative_to(REPO).as_posix() for p in REPO.rglob(pattern) if p.is_file()]
        return [name for name in found if not name.startswith(skip)]


def markdown_files() -> list[Path]:
    tracked = tracked_files("*.md")
    pages = {REPO / name for name in tracked if (REPO / name).is_file()} | set((REPO / "docs").glob("*.md"))
    return sorted(pages)


@pytest.mark.parametrize("page", markdown_files(), ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_resolves_inside_the_repository(page):
    broken = []
    for target in LINK.findall(page.read_text(encoding="utf-8")):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a URL or an anchor on the same page
        path = (page.parent / target.split("#")[0]).resolve()
        if not path.exists() or REPO not in (path, *path.parents):
            broken.append(target)
    assert not broken, f"{page.relative_to(REPO)}: links that do not resolve inside the repository: {broken}"


def test_no_file_points_at_the_specs_outside_the_repository():
    outside = "/".join(("shared", "spec"))  # spelled so that this file does not name it
    offenders = []
    for name in tracked_files():
        path = REPO / name
        readable = path.suffix in (".py", ".md", ".toml") or path.name == "Makefile"
        if readable and path.is_file() and outside in path.read_text(encoding="utf-8", errors="replace"):
            offenders.append(name)
    assert not offenders


def test_docs_ship_with_the_package_and_print():
    topics = sorted(p.stem for p in docs_dir().glob("*.md"))
    assert {"model", "harness"} <= set(topics)
    listed = aros("docs")
    assert listed.code == 0 and listed.err == "" and listed.out.split() == topics
    for topic in ("model", "harness"):
        shown = aros("docs", topic)
        assert shown.code == 0 and shown.err == ""
        assert shown.out == (docs_dir() / f"{topic}.md").read_text(encoding="utf-8")


def test_an_unknown_docs_topic_is_one_line_and_exit_2():
    assert_one_line_exit_2(aros("docs", "no-such-topic"), "no-such-topic", "model")


# Each command's --help through `python -m aros_bench`, in one interpreter: runpy runs the package's
# __main__ as `-m` does (a fresh __main__ module each time), and its sys.exit is caught here.
DASH_M = """
import contextlib, io, json, runpy, sys
found = {}
for name in sys.argv[1:]:
    sys.argv, out, err, code = ["aros_bench", name, "--help"], io.StringIO(), io.StringIO(), None
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            runpy.run_module("aros_bench", run_name="__main__", alter_sys=True)
        except SystemExit as exc:
            code = exc.code
    found[name] = [code, out.getvalue(), err.getvalue()]
print(json.dumps(found))
"""


def test_python_dash_m_reaches_every_command():
    from aros_bench.cli.app import cli

    names = sorted(cli.commands)
    done = subprocess.run(
        [sys.executable, "-c", DASH_M, *names], capture_output=True, text=True, timeout=WAIT_S, check=True
    )
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert sorted(found) == names
    for name, (code, out, err) in found.items():
        assert code == 0, (name, err)
        assert "Usage: aros-bench " + name in out


HEADING = re.compile(r"^#{1,6} ")
FENCE = re.compile(r"^\s*(```|~~~)")


def headings(page: Path) -> list[str]:
    """The Markdown headings of a page, outside fenced code."""
    found, fenced = [], False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced and HEADING.match(line):
            found.append(line)
    return found


def test_the_readme_is_a_front_door():
    """At most 200 lines, linking every page of the site; the measured results live in docs/."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    linked = {target.split("#")[0] for target in LINK.findall(text)}
    pages = {f"docs/{p.name}" for p in (REPO / "docs").glob("*.md")}
    assert pages <= linked, f"pages the README does not link: {sorted(pages - linked)}"


@pytest.mark.parametrize("page", markdown_files(), ids=lambda p: str(p.relative_to(REPO)))
def test_no_heading_names_an_issue(page):
    """Headings say what a section is about; which issue asked for it belongs in the text."""
    named = [line for line in headings(page) if re.search(r"\bissues? \d", line, re.IGNORECASE)]
    assert not named, f"{page.relative_to(REPO)}: {named}"


def test_the_site_lists_every_page_and_only_the_pages():
    """mkdocs.yml's nav names each docs/*.md once (each is also an `aros-bench docs` topic), and the
    package's module is left out of the site."""
    config = (REPO / "mkdocs.yml").read_text(encoding="utf-8")
    nav = re.findall(r"^\s*- (?:[^:\n]+: )?(\S+\.md)\s*$", config, re.MULTILINE)
    assert sorted(nav) == sorted(p.name for p in (REPO / "docs").glob("*.md"))
    assert re.search(r"^docs_dir: docs$", config, re.MULTILINE)
    assert re.search(r"^exclude_docs: \|\n(?:  .*\n)*?  __init__\.py$", config, re.MULTILINE)


def _quick_start(page: str, heading: str) -> list[list[str]]:
    """The `aros-bench` lines of the first sh block after `heading` in `page`."""
    import shlex

    text = (REPO / page).read_text()
    block = text.split(heading, 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    lines = [line.split(" #", 1)[0].strip() for line in block.splitlines()]
    return [shlex.split(line)[1:] for line in lines if line.startswith("aros-bench ")]


@pytest.mark.parametrize(
    ("page", "heading", "at_least"),
    [("docs/quickstart.md", "# Quick start", 21), ("README.md", "## Quick start", 8)],
    ids=["docs-quickstart-every-command", "readme-ten-commands"],
)
def test_the_quick_start_parses_and_writes_only_under_the_users_folders(page, heading, at_least):
    """Item 1: every quick-start line is a command line the CLI takes (click parses it), every sweep
    has its own --out under results/mine/, and the configs it names exist: in docs/quickstart.md,
    which lists every command (more than 20), and in the README's short list."""
    from pathlib import Path

    import click

    from aros_bench.cli.app import cli

    commands = _quick_start(page, heading)
    assert len(commands) >= at_least
    outs = []
    for args in commands:
        command = cli.get_command(click.Context(cli), args[0])
        assert command is not None, args
        if isinstance(command, click.Group):
            command, args = command.get_command(click.Context(command), args[1]), args[1:]
        command.make_context(args[0], list(args[1:]))  # raises on an unknown flag or a bad choice
        if "--out" in args:
            outs.append(args[args.index("--out") + 1])
        if "--config" in args:
            assert Path(args[args.index("--config") + 1]).is_file()
    assert all(out.startswith("results/mine/") for out in outs), outs
    sweeps = [args[args.index("--out") + 1] for args in commands if args[0] == "bench" and "--out" in args]
    assert len(sweeps) == len(set(sweeps)), "two sweeps into one folder"
