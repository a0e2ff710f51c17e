"""Smoke run of every benchmark script in --quick mode (subprocesses, in parallel).

Asserts that each script exits cleanly, prints its Markdown table and writes its CSV/JSON (and,
for the accuracy benchmark, its PNG) under ``tmp_path``. No timing is asserted: the benchmarks
themselves are run on demand (benchmarks/README.md), never in the default suite.
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = {
    "bench_scale.py": ("scale_quick", "| method | m | N"),
    "bench_dense.py": ("dense_quick", "dense/banded (solve)"),
    "bench_arithmetic.py": ("arithmetic_quick", "digits Δ_max"),
    "bench_accuracy.py": ("accuracy_quick", "the front"),
    "bench_exact_cost.py": ("exact_cost_quick", "| backend"),
    "bench_memory.py": ("memory_quick", "| method"),
    "bench_dynamics.py": ("dynamics_quick", "step / matvec"),
    "bench_real_bars.py": ("real_bars_quick", "| case"),
    "bench_adapt.py": ("adapt_quick", "B′ / case"),
}


def test_benchmarks_quick(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg", MPLCONFIGDIR=str(tmp_path / "mpl"), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    procs = {}
    for script in SCRIPTS:
        out = tmp_path / script.removesuffix(".py")
        procs[script] = (out, subprocess.Popen([sys.executable, str(ROOT / "benchmarks" / script), "--quick",
                                                "--out", str(out)], cwd=tmp_path, env=env, text=True,
                                               stdout=subprocess.PIPE, stderr=subprocess.PIPE))
    for script, (out, proc) in procs.items():
        stdout, stderr = proc.communicate()
        assert proc.returncode == 0, f"{script} failed:\n{stderr[-2000:]}"
        name, header = SCRIPTS[script]
        assert header in stdout, f"{script} printed no table:\n{stdout[-2000:]}"
        rows = json.loads((out / f"{name}.json").read_text())["rows"]
        assert rows and all(r.get("status", "ok").startswith("ok") for r in rows), rows
        with (out / f"{name}.csv").open() as fh:
            assert len(list(csv.DictReader(fh))) == len(rows)
    assert (tmp_path / "bench_accuracy" / "accuracy_quick.png").stat().st_size > 10_000
    adapted = next(r for r in json.loads((tmp_path / "bench_adapt" / "adapt_quick.json").read_text())["rows"]
                   if r["case"] == "adapt")
    assert adapted["verified_met"] and adapted["true_error"] <= adapted["tol"] < adapted["no_patch_error"]
