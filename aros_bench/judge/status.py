"""docs/harness.md's statuses, their classes, and the status a claim plus our own check gives."""

from __future__ import annotations

from ..solvers.base import Claim
from ..store.records import CLASS_OF, CLASS_RANK, Status, StatusClass

__all__ = ["CLASS_OF", "CLASS_RANK", "STATUSES", "Status", "StatusClass", "classify"]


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
