"""docs/harness.md's statuses, their classes, and the status a claim plus our own check gives."""

from __future__ import annotations

from ..solvers.base import Claim
from ..store.records import CLASS_OF, CLASS_RANK, Status, StatusClass

__all__ = [
    "CLASS_OF",
    "CLASS_RANK",
    "STATUSES",
    "Status",
    "StatusClass",
    "classify",
    "uncertified",
    "without_point",
    "worker_lost",
]


STATUSES = tuple(Status)


def classify(claim: Claim | None, feasible: bool | None) -> Status:
    """The status from what the solver claimed and what we found; first match wins.
    (not_installed, skipped and error are decided before there is a claim.)"""
    if claim == Claim.TIME_LIMIT:
        return Status.TIME_LIMIT
    if claim == Claim.INFEASIBLE:
        return Status.LOCAL_INFEASIBILITY
    if claim == Claim.CONVERGED:
        return Status.OPTIMAL if feasible else Status.INFEASIBLE_POINT
    if feasible:
        return Status.FEASIBLE
    if claim == Claim.ITERATION_LIMIT:
        return Status.ITERATION_LIMIT
    return Status.FAILED


def without_point(claim: Claim | None) -> Status:
    """A solver's answer with no usable point (none, the wrong size, not finite): its claim says
    why, except that a convergence without a point is a failure."""
    return Status.FAILED if claim == Claim.CONVERGED else classify(claim, False)


def uncertified(status: Status, timed_out: bool) -> Status:
    """An adaptive answer whose final point the certificate did not prove: out of time, or a point
    optimal on its rows whose exchange did not finish (feasible, never optimal)."""
    if timed_out:
        return Status.TIME_LIMIT
    return Status.FEASIBLE if status == Status.OPTIMAL else status


def worker_lost(over_time: bool) -> Status:
    """A worker that ended without sending its record: killed on a limit, else an error."""
    return Status.TIME_LIMIT if over_time else Status.ERROR
