"""Solver plugins behind one contract (base.py), found through the registry."""
