"""The measurements of docs/adaptivity.md: the bundled scene, verified loops on its bar, the effectivity
with interfaces swept through a defect, and the finest grid of the sweep.

    python benchmarks/adapt_effectivity.py            # everything (a few minutes)
    python benchmarks/adapt_effectivity.py --part scene|loops|sweep|fine

Each part prints its rows and a summary line; the doc's numbers are copied from them. The bar is
that of ``scenes/adapt_two_defects.toml``: ℓ = 3, E(x) = 1 − ½ exp(−400(x − ¾)²) − ⅖ exp(−400(x − 11/5)²).

* ``scene``: ``pdcouple run scenes/adapt_two_defects.toml --json``, the record of ``adapt``.
* ``loops``: ``pdcouple.adapt.adapt`` verified, for MSCM, MDCM and VHCM, the free right end with unit
  traction and Dirichlet with f_b = 1, τ = 10⁻⁵, 10⁻⁶, 10⁻⁷, δ = 1/16, m = 4.
* ``sweep``: fixed placements with the first patch's left interface a₁ swept over [1/2, 1] (b₁ = 71/64)
  and its right interface b₁ over [11/16, 71/64] (a₁ = 1/2), steps of 1/64, the second patch at
  [31/16, 5/2]: the a posteriori estimate against the true error (cancellation-safe) for each.
* ``fine``: the sweep's finest grid (δ = 1/32, m = 4, h = 1/128) with both defects inside the patches,
  and the verified loop there for τ = 10⁻⁹, 10⁻¹⁰, 10⁻¹¹, for the three methods.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
E_TWO = "1 - (1/2)*exp(-400*(x - 3/4)**2) - (2/5)*exp(-400*(x - 11/5)**2)"
METHODS = ("MSCM", "MDCM", "VHCM")
SWEEP = (("MSCM", "1/16", 4), ("MSCM", "1/16", 8), ("MSCM", "1/8", 2), ("MSCM", "1/32", 4),
         ("MDCM", "1/16", 4), ("MDCM", "1/8", 8), ("MDCM", "1/32", 4),
         ("VHCM", "1/16", 4), ("VHCM", "1/8", 8), ("VHCM", "1/32", 4))
SECOND = (Fraction(31, 16), Fraction(5, 2))


def problem(bc: str, patches=()):
    from pdcouple import model
    load = {"body_force": "0", "traction": 1} if bc == "mixed" else {"body_force": "1"}
    return model.make_problem(length=3, bc=bc, E=E_TWO, patches=patches or None, **load)


def scene() -> None:
    out = subprocess.run([sys.executable, "-m", "pdcouple", "run", str(ROOT / "scenes" / "adapt_two_defects.toml"),
                          "--json", "--quiet"], capture_output=True, text=True, check=False)
    (rec,) = json.loads(out.stdout)["results"]["adapt"]
    first = rec["history"][0]
    print(json.dumps({k: rec[k] for k in ("patches", "nonlocal_fraction", "estimated_error", "true_error",
                                          "effectivity", "predicted_error", "iterations", "timings")}, indent=1))
    print(f"first placement {first['patches']}: estimated {first['estimated_error']:.3g}, "
          f"predicted {first['predicted_error']:.3g}")


def loops() -> None:
    from pdcouple.adapt import adapt
    rows = []
    for method in METHODS:
        for bc in ("mixed", "dirichlet"):
            for tol in (1e-5, 1e-6, 1e-7):
                r = adapt(problem(bc), method, Fraction(1, 16), 4, tol, verify=True)
                rows.append((method, bc, tol, r.met, r.nonlocal_fraction, r.effectivity, len(r.iterations)))
                print(f"{method} {bc:9s} τ={tol:g}: met {r.met}, fraction {r.nonlocal_fraction:.3f}, "
                      f"effectivity {r.effectivity:.3f}, coupled solves {len(r.iterations)}", flush=True)
    eff = [r[5] for r in rows]
    frac = sorted(rows, key=lambda r: r[4])
    print(f"{len(rows)} runs, all met: {all(r[3] for r in rows)}; effectivity [{min(eff):.3f}, {max(eff):.3f}]; "
          f"fraction from {frac[0][4]:.2f} ({frac[0][0]}, {frac[0][1]}, τ = {frac[0][2]:g}) to "
          f"{frac[-1][4]:.2f} ({frac[-1][0]}, {frac[-1][1]}, τ = {frac[-1][2]:g})")


def _placements(delta: Fraction):
    step = Fraction(1, 64)
    for k in range(33):
        yield (Fraction(1, 2) + k * step, Fraction(71, 64)), SECOND
    for k in range(28):
        yield (Fraction(1, 2), Fraction(11, 16) + k * step), SECOND


def estimate_and_truth(method: str, delta: Fraction, m: int, patches, bc: str = "mixed"):
    """(estimate, true error) of one placement, or None when the layout refuses it."""
    from pdcouple import model
    from pdcouple.adapt import loop
    from pdcouple.adapt.estimate import Bar, posterior
    from pdcouple.adapt.indicator import Indicator
    from pdcouple.loads import nodal_data
    from pdcouple.symbolic.errors import InputError
    try:
        trial = problem(bc, patches)
        disc = model.make_discretization(method=method, delta=delta, m=m)
        options = model.SolverOptions(delta_method="naive")
        model.geometry(trial, disc, options)
    except InputError:
        return None
    h, n = disc.h, int(3 / disc.h)
    data = nodal_data(trial, h, n, options)
    u = loop.coupled_solution(trial, disc, options, data)[0]
    placement = tuple((int(a / h), int(b / h)) for a, b in patches)
    cubic = Indicator.build(loop._problem_with(trial, ()), h, m).cubic_exact
    est, _ = posterior(u, Bar.of(data.E, data.fb, h, n, m, bc, cubic), placement)
    return est, loop.true_error(trial, disc)[0]


def sweep() -> None:
    outside = []
    for method, delta, m in SWEEP:
        delta = Fraction(delta)
        eff = []
        for patches in _placements(delta):
            got = estimate_and_truth(method, delta, m, patches)
            if got is None or got[1] == 0:
                continue
            est, true = got
            eff.append(est / true)
            if not 0.8 <= est / true <= 1.25:
                outside.append((method, delta, m, patches[0], est, true))
        print(f"{method} δ = {delta}, m = {m}: {len(eff)} placements, effectivity [{min(eff):.3f}, {max(eff):.3f}]",
              flush=True)
    for method, delta, m, first, est, true in outside:
        print(f"  outside [0.8, 1.25]: {method} δ = {delta}, m = {m}, first patch [{first[0]}, {first[1]}]: "
              f"estimate {est:.3g}, true {true:.3g}, effectivity {est / true:.3f}")


def fine() -> None:
    from pdcouple.adapt import adapt
    delta = Fraction(1, 32)
    for method in METHODS:
        eff = []
        for b1 in range(63, 72):
            got = estimate_and_truth(method, delta, 4, ((Fraction(1, 2), Fraction(b1, 64)), SECOND))
            if got is not None and got[1] > 0:
                eff.append((got[0] / got[1], got[1]))
        lo, hi = min(e for e, _ in eff), max(e for e, _ in eff)
        print(f"{method} δ = 1/32, m = 4, both defects covered: true errors {min(t for _, t in eff):.2g}–"
              f"{max(t for _, t in eff):.2g}, effectivity [{lo:.3f}, {hi:.3f}]", flush=True)
        for tol in (1e-9, 1e-10, 1e-11):
            r = adapt(problem("mixed"), method, delta, 4, tol, verify=True)
            print(f"  τ = {tol:g}: met {r.met}, fraction {r.nonlocal_fraction:.3f}, effectivity "
                  f"{r.effectivity if r.effectivity is None else round(r.effectivity, 3)}, patches "
                  f"{[[str(a), str(b)] for a, b in r.patches]}", flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--part", choices=("scene", "loops", "sweep", "fine"), action="append")
    args = parser.parse_args(argv)
    for part in args.part or ("scene", "loops", "sweep", "fine"):
        print(f"## {part}", flush=True)
        {"scene": scene, "loops": loops, "sweep": sweep, "fine": fine}[part]()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
