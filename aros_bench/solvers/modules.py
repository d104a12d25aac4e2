"""For a plugin whose solver is a Python module: whether it imports here, and its version."""

from __future__ import annotations

import importlib


def importable(module: str, hint: str = "") -> tuple[bool, str]:
    """available() for a plugin whose solver is a Python module: (True, "") or (False, why not)."""
    try:
        importlib.import_module(module)
    except Exception as error:  # an ImportError, or a broken binary that fails as it loads
        return False, f"{module} is not importable: {error}{hint}"
    return True, ""


def module_version(module: str) -> str | None:
    """version() for such a plugin: the module's __version__, None when it does not import."""
    try:
        return str(importlib.import_module(module).__version__)
    except ImportError:
        return None
