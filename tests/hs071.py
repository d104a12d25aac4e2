"""Hock–Schittkowski problem 71 as a Pyomo model (f* = 17.0140173)."""

import pyomo.environ as pyo

F_STAR = 17.0140173


def hs071() -> pyo.ConcreteModel:
    m = pyo.ConcreteModel(name="hs071")
    start = {1: 1.0, 2: 5.0, 3: 5.0, 4: 1.0}
    m.x = pyo.Var([1, 2, 3, 4], bounds=(1.0, 5.0), initialize=start)
    m.product = pyo.Constraint(expr=m.x[1] * m.x[2] * m.x[3] * m.x[4] >= 25.0)
    m.sphere = pyo.Constraint(expr=sum(m.x[i] ** 2 for i in m.x) == 40.0)
    m.objective = pyo.Objective(expr=m.x[1] * m.x[4] * (m.x[1] + m.x[2] + m.x[3]) + m.x[3])
    return m
