"""Maths over any number type: grasp geometry, the rows of Pa and Pb, Pyomo models, the catalog."""
