"""2-norm condition numbers of the coupled stiffness matrices (section 6.4, Figure 15).

Cond(M) = ‖M‖₂ ‖M⁻¹‖₂ = σ_max / σ_min, as ``numpy.linalg.cond`` computes it in the paper. Two
ways, chosen by size:

* ``dense``: ``numpy.linalg.cond`` (an SVD) for N ≤ ``dense_max`` unknowns (default 3000);
* ``estimate``: Lanczos (``scipy.sparse.linalg.eigsh``) on MᵀM for σ_max² and on M⁻¹M⁻ᵀ for
  1/σ_min², the inverse applied through one sparse LU factorization (``splu``). It is the same
  2-norm quantity, converged to ``tol`` relative accuracy, in O(N) memory.

Each matrix is reported as the paper writes its rows (the coefficients of sections 5.2–5.4, with
their 1/h² and 1/h scalings) and equilibrated: rows, then columns, scaled to unit max-norm
(the scaling of LAPACK ``geequ``). :func:`loglog_slope` fits growth exponents p in Cond ≈ C h^p.
Main entry point: :func:`condition_numbers`. numpy and scipy only.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

DENSE_MAX = 3000


def equilibrate(matrix) -> sps.csr_matrix:
    """D_r M D_c with rows, then columns, of unit max-norm (LAPACK geequ-style scaling)."""
    A = sps.csr_matrix(matrix, dtype=float)
    rows = np.asarray(abs(A).max(axis=1).todense()).ravel()
    if np.any(rows == 0):
        raise np.linalg.LinAlgError("singular matrix: a zero row")
    A = sps.diags(1.0 / rows) @ A
    cols = np.asarray(abs(A).max(axis=0).todense()).ravel()
    if np.any(cols == 0):
        raise np.linalg.LinAlgError("singular matrix: a zero column")
    return sps.csr_matrix(A @ sps.diags(1.0 / cols))


def cond2_dense(matrix) -> float:
    """numpy.linalg.cond (2-norm, via the SVD), as in section 6.4."""
    dense = matrix.toarray() if sps.issparse(matrix) else np.asarray(matrix, dtype=float)
    return float(np.linalg.cond(dense, 2))


def cond2_estimate(matrix, tol: float = 1e-10) -> float:
    """σ_max/σ_min by Lanczos on MᵀM and on (MᵀM)⁻¹ = M⁻¹M⁻ᵀ (one sparse LU), for large N."""
    A = sps.csc_matrix(matrix, dtype=float)
    n = A.shape[0]
    if n < 3:
        return cond2_dense(A)
    At = A.T.tocsc()
    gram = spla.LinearOperator((n, n), matvec=lambda v: At @ (A @ v), dtype=float)
    lu = spla.splu(A)
    inverse_gram = spla.LinearOperator((n, n), matvec=lambda v: lu.solve(lu.solve(np.asarray(v, float), trans="T")),
                                       dtype=float)
    start = np.random.default_rng(0).standard_normal(n)  # a symmetric start can miss the top vector
    big = spla.eigsh(gram, k=1, which="LM", tol=tol, v0=start, return_eigenvectors=False)[0]
    inv_small = spla.eigsh(inverse_gram, k=1, which="LM", tol=tol, v0=start, return_eigenvectors=False)[0]
    return float(np.sqrt(big * inv_small))


def cond2(matrix, dense_max: int = DENSE_MAX) -> tuple[float, str]:
    """(2-norm condition number, 'dense' or 'estimate') chosen by the matrix size."""
    n = matrix.shape[0]
    if n <= dense_max:
        return cond2_dense(matrix), "dense"
    return cond2_estimate(matrix), "estimate"


def condition_numbers(matrix, dense_max: int = DENSE_MAX) -> dict:
    """Both reported numbers of one matrix: as written ('paper') and equilibrated."""
    paper, how = cond2(matrix, dense_max)
    equilibrated, _ = cond2(equilibrate(matrix), dense_max)
    return {"size": int(matrix.shape[0]), "paper": paper, "equilibrated": equilibrated, "how": how}


def loglog_slope(xs, ys) -> float | None:
    """Least-squares slope p of log y = p log x + c (None with fewer than two usable points)."""
    pts = [(float(x), float(y)) for x, y in zip(xs, ys) if x and y and float(x) > 0 and float(y) > 0]
    if len(pts) < 2:
        return None
    lx, ly = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(lx, ly, 1)[0])
