"""Numeric layer of pdcouple: assemble with generated kernels and solve (numpy, scipy, mpmath).

Holds no stencil coefficient: every coefficient comes from a generated module
(``numeric/_generated`` or the cache written by ``symbolic.codegen``). Never imports sympy on
the float path. Importing the package imports none of its modules; import the one you need:

=================  ===========================================================================
``kernels``        load generated modules: :func:`shipped_kernel`, :func:`load_kernel`
``assemble``       banded systems from a kernel: :func:`assemble`, :class:`System`
``solve``          solve in the system's arithmetic: :func:`solve`, :func:`solve_float`,
                   :func:`solve_exact`, :func:`solve_mpmath`
``segmented``      float64 factors, tridiagonal runs + banded core: :class:`SegmentedLU`
``exact``          banded elimination over fmpq, Fraction or mpf: :func:`eliminate`
``delta``          Δ (eq. 65), Δ_max (eq. 66), the cancellation-safe path: :func:`stable_delta`
``refine``         iterative refinement with double-double residuals: :func:`refined_solve`
``residual``       the matrix in double-double and b − A x: :func:`dd_matrix`, :func:`dd_rhs`
``dd``             double-double arithmetic (error-free transformations): :func:`two_sum`
``conditioning``   2-norm condition numbers (section 6.4): :func:`condition_numbers`
=================  ===========================================================================

Main entry points: ``numeric.assemble.assemble``, ``numeric.solve.solve``,
``numeric.delta.stable_delta``.
"""

__all__ = ["assemble", "conditioning", "dd", "delta", "exact", "kernels", "refine", "residual",
           "segmented", "solve"]
