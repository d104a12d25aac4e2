"""mkdocs hook: links from docs/ to the rest of the repository.

The pages under docs/ are read in three places: on GitHub, printed by `aros-bench docs`, and as the
site `mkdocs build` makes. A link such as `[configs/paper.toml](../configs/paper.toml)` works in the
first two, but the site holds only docs/, so mkdocs would report it as not found (and `--strict`
fails on it). This hook checks that every such target exists in the repository, warns when it
does not (so a broken link still fails `mkdocs build --strict`), and renders the link as its text,
unlinked. Links inside docs/ are left to mkdocs, which checks them itself.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

log = logging.getLogger("mkdocs.hooks.outside_links")

LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")
FENCE = re.compile(r"^(```|~~~)")
URL = re.compile(r"^[a-z][a-z0-9+.-]*:")


def _outside_target(target: str, page_dir: Path, docs: Path) -> Path | None:
    """The path a relative link points at when it leaves docs/; None for URLs, anchors and docs/."""
    if URL.match(target) or target.startswith("#"):
        return None
    path = (page_dir / target.split("#")[0]).resolve()
    return None if docs in (path, *path.parents) else path


def on_page_markdown(markdown: str, page, config, files) -> str:
    docs = Path(config["docs_dir"]).resolve()
    repo = docs.parent  # docs/ sits at the top of the repository
    page_dir = (docs / page.file.src_path).parent
    out, fenced = [], False
    for line in markdown.splitlines(keepends=True):
        if FENCE.match(line.lstrip()):
            fenced = not fenced
        if fenced or "](" not in line:
            out.append(line)
            continue

        def unlink(match: re.Match[str]) -> str:
            bang, text, target = match.groups()
            path = _outside_target(target, page_dir, docs)
            if path is None:
                return match.group(0)
            if not path.exists() or repo not in (path, *path.parents):
                log.warning("%s links to %r, which is not in the repository", page.file.src_path, target)
                return match.group(0)
            return text if not bang else f"*{text}*"

        out.append(LINK.sub(unlink, line))
    return "".join(out)
