"""Shared helpers for the benchmark scripts: cases on the paper's bar, child processes, tables.

Every benchmark runs each measurement in a fresh ``python`` child process (so the peak resident
memory, ``resource.getrusage(RUSAGE_SELF).ru_maxrss``, belongs to one case), prints a Markdown
table and writes its rows as CSV and JSON under ``benchmarks/results/`` (or ``--out``).

The bar is the one of Table 1: ℓ = 3, a = 1, b = 2, E = 1. A target of N unknowns is met with
p = N // 3 grid intervals per unit length, h = 1/p, δ = m h, so N ≈ 3p + 1 (+ the overlap copies).
"""
from __future__ import annotations

import csv
import json
import math
import os
import resource
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
LENGTH, A, B = Fraction(3), Fraction(1), Fraction(2)

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def make_case(method: str, delta, m: int, solution: str = "x**4", bc: str = "mixed",
              arithmetic: str = "float64", dps: int = 50, delta_method: str | None = None, variant=None):
    """A checked :class:`pdcouple.model.Case` on the Table-1 bar (``delta_method`` None: the default)."""
    from pdcouple.model import make_case as build
    return build(method=method, delta=Fraction(delta), m=m, length=LENGTH, a=A, b=B, bc=bc, solution=solution,
                 variant=variant, arithmetic=f"mpmath:{dps}" if arithmetic == "mpmath" else arithmetic,
                 delta_method=delta_method or "stable")


def solve_case(case, reference=None):
    """``pdcouple.pipeline.run`` on a case (its own FDM reference unless ``reference`` is given)."""
    from pdcouple.pipeline import run
    return run(case.problem, case.disc, case.options, reference)


def reference_of(case):
    """The FDM reference of the case's grid (``pdcouple.pipeline.solve_reference``)."""
    from pdcouple.pipeline import solve_reference
    return solve_reference(case.problem, case.disc.h, case.options)


def warm_up(case) -> None:
    """Import the kernels (coupled and FDM) and parse the solution before any clock starts."""
    from pdcouple.kernels import kernel
    from pdcouple.loads import manufactured_solution
    kernel(case.disc.method, case.problem.bc, case.disc.m, case.disc.kernel_variant)
    kernel("FDM", case.problem.bc, case.disc.m)
    manufactured_solution(case.problem.solution, case.problem.E)


def delta_for_unknowns(n_target: int, m: int) -> Fraction:
    """δ = m h with h = 1 / (n_target // 3): about n_target unknowns on the bar of length 3."""
    return Fraction(m, max(1, n_target // 3))


def delta_method_of(case) -> str:
    return case.options.delta_method


def peak_rss_mb() -> float:
    """Peak resident set size of this process in MiB (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_child(script: Path, args: list[str], timeout: float | None = None) -> dict:
    """Run ``script --child ARGS`` in a fresh interpreter; parse the last JSON line it prints."""
    cmd = [sys.executable, str(script), "--child", *args]
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    start = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"status": f"timeout after {timeout:.0f} s"}
    wall = time.perf_counter() - start
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"status": f"failed (rc {proc.returncode}): {tail[:200]}"}
    record = json.loads(lines[-1])
    record.setdefault("status", "ok")
    record["child_wall_s"] = wall
    record["load_avg_1m"] = os.getloadavg()[0]     # other work on the machine inflates timings
    return record


def fit_exponent(ns, ts) -> float | None:
    """Least-squares slope of log t against log N (None with fewer than two usable points)."""
    pts = [(math.log(n), math.log(t)) for n, t in zip(ns, ts) if n and t and t > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx else None


def fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        if value == 0:
            return "0"
        if abs(value) >= 1e4 or abs(value) < 1e-3:
            return f"{value:.3e}"
        return f"{value:.4g}"
    return str(value)


def markdown_table(rows: list[dict], columns: list[str], headers: list[str] | None = None) -> str:
    headers = headers or columns
    cells = [[fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(headers)]
    line = lambda items: "| " + " | ".join(s.ljust(w) for s, w in zip(items, widths)) + " |"
    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(headers), sep, *map(line, cells)])


def write_results(name: str, rows: list[dict], out: Path, meta: dict | None = None) -> tuple[Path, Path]:
    """``out/name.csv`` (flat rows) and ``out/name.json`` ({"meta": ..., "rows": ...})."""
    out.mkdir(parents=True, exist_ok=True)
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    csv_path, json_path = out / f"{name}.csv", out / f"{name}.json"
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: json.dumps(v) if isinstance(v, (dict, list)) else v for k, v in r.items()})
    meta = dict(meta or {})
    meta.setdefault("machine", machine())
    json_path.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1, default=str) + "\n")
    return csv_path, json_path


def machine() -> dict:
    import numpy
    import scipy
    info = {"cpus": os.cpu_count(), "python": sys.version.split()[0], "numpy": numpy.__version__,
            "scipy": scipy.__version__, "platform": sys.platform}
    try:
        with open("/proc/cpuinfo") as fh:
            info["cpu"] = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), "")
    except OSError:
        pass
    try:
        import flint
        info["python-flint"] = flint.__version__
    except ImportError:
        info["python-flint"] = None
    return info


def add_common_args(parser, default_out: Path = RESULTS) -> None:
    parser.add_argument("--quick", action="store_true", help="small sizes only (seconds), for smoke tests")
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the CSV/JSON data")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds allowed per child run")
    parser.add_argument("--child", nargs="*", help=argparse_suppress())


def argparse_suppress():
    import argparse
    return argparse.SUPPRESS
