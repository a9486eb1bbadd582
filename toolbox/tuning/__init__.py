"""Tuning the gains of any heading-control law with the metaheuristics of :mod:`toolbox.optim`."""
