"""Where a URDF named on the command line is, and where it came from (the provenance a robot file
keeps): a file path, or a package-relative path PACKAGE/REST inside an installed distribution
(example-robot-data/robots/panda_description/urdf/panda.urdf)."""

from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path, PurePosixPath

from ..errors import UserError


def _licence_beside(path: Path) -> str:
    """The first two lines of a LICENSE file in the URDF's folder or its parent (a robot
    description's own licence, e.g. "Apache License Version 2.0, January 2004")."""
    for folder in (path.parent, path.parent.parent):
        licence = folder / "LICENSE"
        if licence.is_file():
            lines = [
                line.strip() for line in licence.read_text(errors="replace").splitlines() if line.strip()
            ]
            return f"{' '.join(lines[:2])} ({licence.parent.name}/LICENSE)"
    return ""


def resolve_urdf(given: str) -> tuple[Path, dict[str, str]]:
    """The URDF's path on this machine and its provenance: package, version, file, license, sha256."""
    text = given.removeprefix("package://")
    path = Path(text)
    provenance: dict[str, str] = {}
    if path.is_file() and not given.startswith("package://"):
        provenance["file"] = given
    else:
        package = PurePosixPath(text).parts[0] if text else ""
        try:
            dist = metadata.distribution(package)
        except (metadata.PackageNotFoundError, ValueError):
            raise UserError(f"{given}: no such file, nor a path inside an installed package") from None
        found = [f for f in dist.files or () if str(f).endswith(text)]
        if not found:
            raise UserError(f"{given}: package {package} {dist.version} holds no such file")
        path = Path(str(dist.locate_file(found[0])))
        licence = dist.metadata["License-Expression"] or dist.metadata["License"] or "not stated"
        provenance |= {"package": package, "version": dist.version, "file": text, "license": licence}
    beside = _licence_beside(path)
    if beside:
        provenance["file_license"] = beside
    provenance["file_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    return path, provenance
