"""Which OpenBLAS kernel this process computes with, and which others this CPU can run.

The same solve can reach another local optimum under another BLAS kernel (scipy-slsqp's P3b at
Δ = 0.05: 0.135628 with SkylakeX, 0.111960 with Haswell, Zen and Prescott; issue 21), so a record
names its kernel (`provenance.blas`) and the regression baseline pins only what every kernel gives.
OpenBLAS reads OPENBLAS_CORETYPE once, when it loads: a process runs another kernel only if it is
started with that variable set.
"""

from __future__ import annotations

import ctypes
import importlib.util
import platform
import sys
from functools import cache
from pathlib import Path

CORETYPE_VARIABLE = "OPENBLAS_CORETYPE"
# The kernels issue 21 measured, each with the CPU flags (/proc/cpuinfo) it needs.
KERNEL_FLAGS: dict[str, frozenset[str]] = {
    "Haswell": frozenset({"avx2", "fma"}),
    "Zen": frozenset({"avx2", "fma"}),
    "Prescott": frozenset({"pni"}),  # SSE3
    "SkylakeX": frozenset({"avx512f", "avx512cd", "avx512bw", "avx512dq", "avx512vl"}),
}
KERNELS = tuple(KERNEL_FLAGS)
# What OpenBLAS names a forced kernel once loaded (threadpoolctl's `architecture`), as seen with
# numpy 2.x's scipy-openblas 0.3.x: Zen runs the Haswell kernels (hence their equal objectives), and
# Prescott the Katmai ones.
REPORTED_AS: dict[str, frozenset[str]] = {
    "Zen": frozenset({"Zen", "Haswell"}),
    "Prescott": frozenset({"Prescott", "Katmai"}),
}


def reported_as(kernel: str) -> frozenset[str]:
    """The names a process forced to `kernel` may report for itself."""
    return REPORTED_AS.get(kernel, frozenset({kernel}))


# `other`: the first of these that runs here and is not the process's own; SkylakeX and Haswell
# first, the pair whose results differed.
OTHER_PREFERENCE = ("SkylakeX", "Haswell", "Prescott", "Zen")


@cache
def native_kernel() -> str | None:
    """The kernel of the OpenBLAS that numpy and scipy load in this process, e.g. "SkylakeX"
    (None when the BLAS is not OpenBLAS)."""
    import numpy  # noqa: F401  (loads the BLAS that threadpoolctl then reads)
    from threadpoolctl import threadpool_info

    _load_scipy_blas()

    names = sorted(
        {str(lib.get("architecture")) for lib in threadpool_info() if lib.get("internal_api") == "openblas"}
    )
    return "/".join(names) if names else None


def _load_scipy_blas() -> None:
    """Load the OpenBLAS scipy computes with, for threadpoolctl to read. From its wheel's
    scipy.libs folder when scipy is not imported yet: beside Pyomo, `import scipy` costs about
    0.9 s of CPU (Pyomo's import hook on scipy imports scipy.stats), which a record of a solver
    that never uses scipy should not pay. Loading the file is what importing scipy.linalg does
    to the BLAS; a scipy built against another BLAS is imported."""
    spec = None if "scipy" in sys.modules else importlib.util.find_spec("scipy")
    if spec is not None and spec.origin is not None:
        bundled = sorted((Path(spec.origin).parent.parent / "scipy.libs").glob("libscipy_openblas*.so*"))
        if bundled:
            for library in bundled:
                ctypes.CDLL(str(library))
            return
    import scipy.linalg  # noqa: F401


def _cpu_flags() -> frozenset[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return frozenset(line.split(":", 1)[1].split())
    except OSError:
        pass
    return frozenset()


@cache
def runnable_kernels() -> tuple[str, ...]:
    """The named kernels this CPU can execute (x86-64 only; forcing a kernel whose instructions the
    CPU lacks would crash the process)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return ()
    flags = _cpu_flags()
    return tuple(kernel for kernel, needs in KERNEL_FLAGS.items() if needs <= flags)


def other_kernel() -> str | None:
    """One named kernel this CPU runs that is not this process's own, or None."""
    own = native_kernel()
    for kernel in OTHER_PREFERENCE:
        if kernel in runnable_kernels() and kernel != own:
            return kernel
    return None
