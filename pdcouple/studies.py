"""Studies of section 6: δ- and m-convergence, the κ study (6.3, Fig. 14), conditioning (6.4, Fig. 15).

Each function takes solved :class:`~pdcouple.pipeline.Solved` objects (or condition numbers)
and returns a JSON-ready dict. Observed orders are least-squares slopes of log(error) against
log δ or log h, always on a maximum error (never a mean):

* δ-convergence (m fixed): Δ_max of eq. (66) and max |u_CM − u| against δ (expected order 2);
* m-convergence (δ fixed, h = δ/m → 0): Δ(x) tends to a limit that is not zero, so the order is
  fitted on max_x |Δ_h(x) − Δ_h'(x)| between successive grids, on their common nodes, and on
  |Δ_max − v_max| (eq. 67 without the division) when v_max is known;
* κ study: κ = (2E/δ²)(1 + c δ²) (eq. 9 corrected at order δ²) over c; the best c minimizes
  max |Δ|;
* conditioning: Cond₂ as written and equilibrated, growth exponent p in Cond ≈ C h^p.
"""
from __future__ import annotations

from fractions import Fraction
from math import gcd

import numpy as np

from pdcouple.numeric.conditioning import loglog_slope
from pdcouple.symbolic.modeling_error import relative_error
from pdcouple.symbolic.numbers import fraction_str


MIN_POINTS = 3   # an order is fitted through at least three points: through two it is not a fit


def _order(xs, ys) -> float | None:
    """The fitted order (least-squares log-log slope), or None with fewer than MIN_POINTS points."""
    usable = [(x, y) for x, y in zip(xs, ys) if x and y and float(x) > 0 and float(y) > 0]
    if len(usable) < MIN_POINTS:
        return None
    return loglog_slope([p[0] for p in usable], [p[1] for p in usable])


def _floats(values) -> np.ndarray:
    return np.array([float(v) for v in values], dtype=float)


def _common(result_a, result_b) -> float:
    """max |Δ_a − Δ_b| on the grid nodes the two results share."""
    ha, hb = Fraction(result_a.disc.h), Fraction(result_b.disc.h)
    lcm = Fraction(ha.numerator * hb.numerator // gcd(ha.numerator, hb.numerator),
                   gcd(ha.denominator, hb.denominator))
    da, db = _floats(result_a.delta)[::int(lcm / ha)], _floats(result_b.delta)[::int(lcm / hb)]
    n = min(len(da), len(db))
    return float(np.max(np.abs(da[:n] - db[:n])))


def delta_convergence(results) -> dict:
    """Rows per δ (m fixed) and the observed orders of Δ_max and of max |u_CM − u| in δ."""
    results = sorted(results, key=lambda r: r.disc.delta, reverse=True)
    rows = [{"delta": fraction_str(r.disc.delta), "h": float(r.disc.h), "delta_max": float(r.delta_max),
             "max_abs_delta": float(np.max(np.abs(_floats(r.delta)))), "max_error": float(r.max_error)}
            for r in results]
    deltas = [r.disc.delta for r in results]
    return {"rows": rows,
            "order_delta_max": _order(deltas, [abs(row["delta_max"]) for row in rows]),
            "order_max_abs_delta": _order(deltas, [row["max_abs_delta"] for row in rows]),
            "order_max_error": _order(deltas, [row["max_error"] for row in rows])}


def m_convergence(results, v_max: float | None = None) -> dict:
    """Rows per m (δ fixed); orders in h of successive changes of Δ and of |Δ_max − v_max|."""
    results = sorted(results, key=lambda r: r.disc.m)
    rows = []
    for i, r in enumerate(results):
        row = {"m": r.disc.m, "h": float(r.disc.h), "delta_max": float(r.delta_max),
               "change_to_next": _common(r, results[i + 1]) if i + 1 < len(results) else None}
        if v_max is not None:
            row["v_max"] = v_max
            row["gap_to_v_max"] = abs(float(r.delta_max) - v_max)
            row["relative_error"] = relative_error(r.delta_max, v_max)
        rows.append(row)
    changes = [(row["h"], row["change_to_next"]) for row in rows if row["change_to_next"] is not None]
    out = {"rows": rows, "order_change": _order([c[0] for c in changes], [c[1] for c in changes])}
    if v_max is not None:
        out["order_gap_to_v_max"] = _order([row["h"] for row in rows], [row["gap_to_v_max"] for row in rows])
    return out


def kappa_factor(c: Fraction, delta: Fraction) -> Fraction:
    """κ / (2E/δ²) = 1 + c δ² (section 6.3)."""
    return 1 + c * delta * delta


def kappa_study(pairs, E: Fraction = Fraction(1)) -> dict:
    """``pairs`` of (c, CaseResult): rows per c and the c of minimal max |Δ| (Figure 14)."""
    rows = []
    for c, r in sorted(pairs, key=lambda p: p[0]):
        d = _floats(r.delta)
        factor = kappa_factor(c, r.disc.delta)
        rows.append({"c": fraction_str(c), "c_float": float(c), "kappa": float(2 * E / r.disc.delta ** 2 * factor),
                     "kappa_exact": fraction_str(2 * E / r.disc.delta ** 2 * factor),
                     "delta_max": float(r.delta_max), "max_abs_delta": float(np.max(np.abs(d)))})
    best = min(rows, key=lambda row: row["max_abs_delta"])
    nominal = next((row for row in rows if row["c_float"] == 0), None)
    return {"rows": rows, "best_c": best["c"], "best_kappa": best["kappa"],
            "best_max_abs_delta": best["max_abs_delta"],
            "nominal_max_abs_delta": nominal["max_abs_delta"] if nominal else None,
            "reduction": nominal["max_abs_delta"] / best["max_abs_delta"] if nominal and best["max_abs_delta"] else None}


def paper_row_scale(method: str, bc: str, size: int, h: Fraction) -> "np.ndarray":
    """Row factors that turn an assembled matrix into the one the paper's code conditions (Figure 15).

    The assembled rows are as section 5 writes them: finite-difference and peridynamic rows
    O(1/h²), stress and Neumann rows O(1/h), displacement and Dirichlet rows 1. The paper's code
    differs in three rows only: the FDM matrix's x = 0 row and its Dirichlet x = ℓ row, and the
    VHCM matrix's x = 0 row, carry the factor 1/(2h²) of the interior rows instead of 1. (Its MSCM
    scripts for a ≠ 1 also have one stress row at b + 2h with a stencil error, (−11, 18, −9)/(2h)
    without the 2/(6h) term, worth 0.03–0.4 % of the MSCM condition number; that error is not
    reproduced.) With these rows the condition numbers grow per halving of δ (m = 2) by about
    11.3 for MDCM, 5.65 for MSCM, VHCM and FDM with mixed BCs and 4.0 for FDM with Dirichlet BCs.
    """
    scale = np.ones(size)
    factor = float(1 / (2 * Fraction(h) ** 2))
    if method in ("FDM", "VHCM"):
        scale[0] = factor
    if method == "FDM" and bc == "dirichlet":
        scale[-1] = factor
    return scale


def condition_study(entries) -> dict:
    """``entries`` of (method, δ, h, numbers): rows and growth exponents in h per method."""
    rows, by_method = [], {}
    for method, delta, h, numbers in entries:
        row = {"method": method, "delta": fraction_str(delta), "h": float(h)} | numbers
        rows.append(row)
        by_method.setdefault(method, []).append(row)
    exponents = {}
    for method, group in by_method.items():
        hs = [row["h"] for row in group]
        exponents[method] = {"paper": loglog_slope(hs, [row["paper"] for row in group]),
                             "equilibrated": loglog_slope(hs, [row["equilibrated"] for row in group])}
    return {"rows": rows, "growth_exponent_in_h": exponents}
