"""From files to dataclasses (no Pyomo): scenes, grips, the motion law and time grid, instances."""
