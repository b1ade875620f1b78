"""Metrics of the paper (energy, actuation coefficient, smoothness, bound violations) and evaluation."""
