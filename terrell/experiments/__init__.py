"""Numerical experiments reproducing the paper's measurements (no GPU needed).

- :mod:`terrell.experiments.retarded_time` — iteration counts of the retarded-time solvers
  for each initial guess (the paper's figures 11 and 12).
"""
