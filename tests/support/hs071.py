"""Hock–Schittkowski problem 71 as the package builds it for the conformance checks
(aros_bench/solvers/bench.py), and an infeasible variant of it."""

from __future__ import annotations

from typing import TYPE_CHECKING

from aros_bench.solvers.bench import HS071_F_STAR, Bench

if TYPE_CHECKING:
    from aros_bench.nlp.compiled import CompiledNLP

F_STAR = HS071_F_STAR  # 17.0140173


def hs071() -> CompiledNLP:
    """HS071 compiled afresh (its Pyomo model is the NLP's `source`)."""
    bench = Bench()
    try:
        return bench.hs071()
    finally:
        bench.scratch.cleanup()


def infeasible_hs071() -> CompiledNLP:
    """HS071 with its sphere row moved to Σ x² = 200: at most 100 on [1, 5]⁴, so no point is feasible."""
    from aros_bench.nlp.compiled import compile_model

    model = hs071().source
    assert model is not None
    model.sphere.set_value(sum(model.x[i] ** 2 for i in model.x) == 200.0)
    return compile_model(model)
