"""The one line a first compile of the engine says before its silence (issue 22 item 7):
`aros-bench: compiling the engine for 4 objects (once, about 58 s)` on stderr.

How long: MEASURED_S holds what building the functions, generating the C and compiling it took for
1–4 objects on the 2-core development machine under a load of about 3 (the C compile is > 95 % of
it, and grows by 13–19 s per object), and for 9 and 17 objects under a 2-core stress (load 5–6;
sweep/prep_cost.py says how); counts between them are interpolated, counts beyond 17 extend the
table's mean slope (9.5 s per object). Each compile records
its own time in its entry's manifest (`compile_s`), and once the cache holds any, the estimate is
scaled by how much faster or slower this machine was than MEASURED_S (the median ratio of the
entries that record one), so that the second new count of a slow machine is estimated from the
first.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

from . import cache

MEASURED_S = {1: 9.6, 2: 25.8, 3: 38.7, 4: 58.0, 9: 152.3, 17: 160.8}
RATIO_BOUNDS = (0.1, 10.0)  # a manifest's time is a hint, not something to trust blindly
COMPILE_S = "compile_s"  # the manifest key of a compile's own time

_said: set[tuple[str, int]] = set()


def measured_s(n_objects: int) -> float:
    """MEASURED_S, interpolated between its counts and extended past its last by its mean slope."""
    counts = sorted(MEASURED_S)
    if n_objects <= counts[0]:
        return MEASURED_S[counts[0]]
    first, last = counts[0], counts[-1]
    if n_objects >= last:
        slope = (MEASURED_S[last] - MEASURED_S[first]) / (last - first)
        return MEASURED_S[last] + slope * (n_objects - last)
    high = next(c for c in counts if c >= n_objects)
    low = max(c for c in counts if c <= n_objects)
    if low == high:
        return MEASURED_S[low]
    share = (n_objects - low) / (high - low)
    return MEASURED_S[low] + share * (MEASURED_S[high] - MEASURED_S[low])


def _recorded(root: Path) -> list[tuple[int, float]]:
    """(object count, seconds) of the compiles this cache's manifests record."""
    found = []
    try:
        manifests = list(root.glob("aros_point_*-*/" + cache.MANIFEST))
    except OSError:
        return []
    for path in manifests:
        try:
            manifest = json.loads(path.read_text())
            count, seconds = int(manifest["shape"]["n_objects"]), float(manifest[COMPILE_S])
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if count >= 1 and seconds > 0:
            found.append((count, seconds))
    return found


def estimate_s(n_objects: int) -> float:
    """Seconds a first compile for `n_objects` objects should take here (see the module's text)."""
    ratios = [seconds / measured_s(count) for count, seconds in _recorded(cache.cache_dir())]
    low, high = RATIO_BOUNDS
    ratio = min(high, max(low, statistics.median(ratios))) if ratios else 1.0
    return measured_s(n_objects) * ratio


def say_compiling(robot_key: str, n_objects: int) -> None:
    """The line, once per robot and object count and process. Written to sys.stderr as it is when
    called, so that a sweep's progress bar (which redirects it) prints it above the bar."""
    if (robot_key, n_objects) in _said:
        return
    _said.add((robot_key, n_objects))
    seconds = estimate_s(n_objects)
    noun = "object" if n_objects == 1 else "objects"
    print(
        f"aros-bench: compiling the engine for {n_objects} {noun} (once, about {seconds:.0f} s)",
        file=sys.stderr,
        flush=True,
    )
