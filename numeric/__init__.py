"""Numeric layer of pdcouple: assemble with generated kernels and solve (numpy, scipy, mpmath).

Holds no stencil coefficient: every coefficient comes from a generated module
(``numeric/_generated`` or the cache written by ``symbolic.codegen``). Never imports sympy on
the float path. Main entry points: :func:`numeric.assemble.assemble`, :func:`numeric.solve.solve`,
:func:`numeric.delta.delta`.
"""
from .assemble import System, assemble
from .kernels import load_kernel, shipped_kernel
from .solve import solve

__all__ = ["System", "assemble", "load_kernel", "shipped_kernel", "solve"]
