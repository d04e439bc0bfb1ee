"""The model layer: parameters, factors, physics, the vectorised solver (imports nothing above)."""
