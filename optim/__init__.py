"""Optimisation layer: paths, time-optimal parameterisation, optimal control, synthesis."""
