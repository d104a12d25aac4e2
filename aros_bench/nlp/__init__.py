"""Presolve, Pyomo → casadi, and the compiled NLP: the only thing solvers see."""
