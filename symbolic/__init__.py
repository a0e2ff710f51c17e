"""Exact symbolic layer of pdcouple.

Derives stencils, degree-of-freedom layouts and modeling errors in exact rational arithmetic
(sympy) and generates the numpy assembly modules that ``numeric`` runs. Importing this package
is cheap: sympy is imported by the submodules that need it, not here.
"""
