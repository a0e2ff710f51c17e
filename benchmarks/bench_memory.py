"""Peak memory of one float64 solve (stable and naive Δ), measured, then fitted per band slot.

Each point runs :func:`pdcouple.api.solve` in a fresh child process under ``tracemalloc``
(numpy reports its array buffers to it) and records the traced peak and the peak RSS. A band
of B = lower + upper + 1 diagonals over N unknowns holds 8 N B bytes; the run holds several such
bands at once (the matrix, the padded LU work array of 2·lower + upper + 1 rows, on the stable
path the double-double low parts) plus O(N) vectors. The fit

    peak ≈ 8 N (k_band · B + k_vector)

(least squares on the relative error) gives the factors that ``pdcouple/limits.py`` holds
(MEMORY_FACTORS); the script prints them and writes ``memory.json``.

    python benchmarks/bench_memory.py          # ~2 min
    python benchmarks/bench_memory.py --quick
"""
from __future__ import annotations

import argparse
import json
import sys
import time
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import add_common_args, markdown_table, peak_rss_mb, run_child, write_results  # noqa: E402

POINTS = [(method, m, inv_h, dm) for dm in ("stable", "naive") for method in ("MSCM", "MDCM", "VHCM")
          for m, inv_h in ((2, 8192), (8, 8192), (8, 65536), (8, 262144), (32, 8192), (32, 65536),
                           (128, 4096), (128, 16384), (512, 2048), (512, 4096))
          if not (method == "VHCM" and m > 256)]         # VHCM kernels beyond m ≈ 300 are refused
QUICK = [("MSCM", 2, 1024, "stable"), ("MSCM", 8, 4096, "naive")]


def measure(method: str, m: int, inv_h: int, delta_method: str) -> dict:
    """One solve through the Python API under tracemalloc: traced peak, N, bands."""
    from pdcouple import api
    from bench_exact_cost import bands
    case = api.case(method=method, delta=f"{m}/{inv_h}", m=m, delta_method=delta_method)
    api.solve(method=method, delta="1/4", m=2, delta_method=delta_method)     # imports, lambdify
    lower, upper = bands(method, m)
    tracemalloc.start()
    start = time.perf_counter()
    result = api.solve(case)
    elapsed = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    n, band = result.dofs, lower + upper + 1
    return {"method": method, "m": m, "inv_h": inv_h, "delta_method": delta_method, "N": n, "lower": lower,
            "upper": upper, "traced_peak_mb": peak / 2 ** 20, "per_slot": peak / (8 * n * band),
            "total_s": elapsed, "peak_rss_mb": peak_rss_mb()}


def fit(rows: list[dict]) -> dict:
    """(k_band, k_vector) minimising Σ (pred/peak − 1)², pred = 8 N (k_band B + k_vector)."""
    xs = [(8 * r["N"] * (r["lower"] + r["upper"] + 1), 8 * r["N"]) for r in rows]
    ps = [r["traced_peak_mb"] * 2 ** 20 for r in rows]
    s11 = sum((a / p) ** 2 for (a, _), p in zip(xs, ps))
    s22 = sum((b / p) ** 2 for (_, b), p in zip(xs, ps))
    s12 = sum(a * b / p ** 2 for (a, b), p in zip(xs, ps))
    y1 = sum(a / p for (a, _), p in zip(xs, ps))
    y2 = sum(b / p for (_, b), p in zip(xs, ps))
    det = s11 * s22 - s12 ** 2
    k_band, k_vector = (y1 * s22 - y2 * s12) / det, (y2 * s11 - y1 * s12) / det
    ratios = [(k_band * a + k_vector * b) / p for (a, b), p in zip(xs, ps)]
    return {"k_band": k_band, "k_vector": k_vector, "min_ratio": min(ratios), "max_ratio": max(ratios),
            "max_per_slot": max(r["per_slot"] for r in rows), "points": len(rows)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_args(parser)
    args = parser.parse_args(argv)
    if args.child is not None:
        method, m, inv_h, delta_method = args.child
        print(json.dumps(measure(method, int(m), int(inv_h), delta_method)))
        return 0
    rows = []
    for point in QUICK if args.quick else POINTS:
        if args.quick:
            r = measure(*point) | {"status": "ok (in-process)"}
        else:
            r = run_child(Path(__file__), [str(p) for p in point], args.timeout)
            r |= dict(zip(("method", "m", "inv_h", "delta_method"), point))
        rows.append(r)
        print(f"  {point}: {r.get('traced_peak_mb', float('nan')):.1f} MB {r.get('status')}", file=sys.stderr, flush=True)
    fits = {}
    for dm in ("stable", "naive"):
        usable = [r for r in rows if r["delta_method"] == dm and r.get("status", "").startswith("ok")]
        if len(usable) >= 2:
            fits[dm] = fit(usable)
    cols = ["method", "m", "inv_h", "delta_method", "N", "lower", "upper", "traced_peak_mb", "per_slot",
            "peak_rss_mb", "total_s", "status"]
    print("## Peak traced memory of one api.solve (float64)\n")
    print(markdown_table(rows, cols, ["method", "m", "1/h", "Δ path", "N", "l", "u", "traced peak MB",
                                      "peak / (8 N B)", "peak RSS MB", "total s", "status"]))
    print("\n## Fitted peak ≈ 8 N (k_band B + k_vector), B = l + u + 1\n")
    print(markdown_table([{"delta_method": d} | f for d, f in fits.items()],
                         ["delta_method", "k_band", "k_vector", "min_ratio", "max_ratio", "max_per_slot", "points"]))
    name = "memory_quick" if args.quick else "memory"
    csv_path, json_path = write_results(name, rows, args.out, {"command": " ".join(sys.argv), "fits": fits})
    print(f"\nwrote {csv_path} and {json_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
