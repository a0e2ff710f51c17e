"""pdcouple.limits: the size, memory and time guards and the parsing of their variables."""
from __future__ import annotations

import subprocess
import sys
import tracemalloc

import pytest

from pdcouple import limits
from pdcouple.limits import (COST_MODEL, MAX_EXACT_UNKNOWNS, MAX_SECONDS, MAX_UNKNOWNS, check_cost, check_memory,
                             check_unknowns, exact_cost_estimate, max_memory, max_seconds, max_unknowns,
                             memory_estimate)
from pdcouple.symbolic.errors import InputError

GIB = 2 ** 30
VARIABLES = ("PDCOUPLE_MAX_UNKNOWNS", "PDCOUPLE_MAX_EXACT_UNKNOWNS", "PDCOUPLE_MAX_MEMORY", "PDCOUPLE_MAX_SECONDS")
READERS = {"PDCOUPLE_MAX_UNKNOWNS": lambda env: max_unknowns("float64", env),
           "PDCOUPLE_MAX_EXACT_UNKNOWNS": lambda env: max_unknowns("exact", env),
           "PDCOUPLE_MAX_MEMORY": max_memory, "PDCOUPLE_MAX_SECONDS": max_seconds}


def test_module_is_plain_python():
    code = ("import sys, pdcouple.limits, pdcouple.publish\n"
            "print(sorted({'numpy', 'scipy', 'sympy'} & set(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_defaults_and_overrides():
    assert max_unknowns(environ={}) == MAX_UNKNOWNS and max_unknowns("exact", {}) == MAX_EXACT_UNKNOWNS
    assert max_unknowns("mpmath", {"PDCOUPLE_MAX_UNKNOWNS": "5"}) == MAX_EXACT_UNKNOWNS
    assert max_unknowns(environ={"PDCOUPLE_MAX_UNKNOWNS": " 1_000 "}) == 1000
    assert max_seconds({}) == MAX_SECONDS and max_seconds({"PDCOUPLE_MAX_SECONDS": "7"}) == 7
    physical = limits.physical_memory()
    assert physical is None or max_memory({}) == int(limits.MEMORY_FRACTION * physical)
    assert max_memory({"PDCOUPLE_MAX_MEMORY": "12G"}) == 12 * GIB
    assert max_memory({"PDCOUPLE_MAX_MEMORY": "3t"}) == 3 * 2 ** 40
    assert max_memory({"PDCOUPLE_MAX_MEMORY": "4096"}) == 4096


@pytest.mark.parametrize("variable", VARIABLES)
@pytest.mark.parametrize("value", ["0", "-3", "ten", "1e6", "1.5", "0x10", "١٢", "9" * 19, "9" * 5000,
                                   "1" + "0" * 4999, "12GiB", "G", "∞"])
def test_bad_values_are_one_short_line_naming_the_variable(variable, value):
    with pytest.raises(InputError) as info:
        READERS[variable]({variable: value})
    assert info.value.argument == variable
    assert "\n" not in info.value.rule and len(info.value.rule) < 200
    assert "positive integer" in info.value.rule


def test_check_unknowns_message():
    check_unknowns(MAX_UNKNOWNS, environ={})
    with pytest.raises(InputError, match="more than the limit of 5 for float64") as info:
        check_unknowns(6, limit=5, what="h = 1/8:")
    assert info.value.argument == "delta" and info.value.rule.startswith("h = 1/8: the system would have 6 unknowns")
    with pytest.raises(InputError, match="PDCOUPLE_MAX_EXACT_UNKNOWNS"):
        check_unknowns(8, "exact", environ={"PDCOUPLE_MAX_EXACT_UNKNOWNS": "7"})


def test_memory_estimate_grows_with_size_and_band():
    base = memory_estimate(10_000, 8, 8)
    assert memory_estimate(20_000, 8, 8) == pytest.approx(2 * base, rel=1e-6)
    assert memory_estimate(10_000, 16, 16) > base
    assert memory_estimate(10_000, 8, 8, delta_method="naive") == base      # both Δ paths peak alike
    assert memory_estimate(10_000, 8, 8, "exact") > base          # Python objects, not 8-byte floats
    # the band term: at least the matrix (B rows) and the LU work array (2l + u + 1 rows) of 8 bytes
    n, l, u = 100_000, 4100, 4100
    assert memory_estimate(n, l, u) >= 8 * n * ((l + u + 1) + (2 * l + u + 1))


def test_the_m_4096_case_is_refused_before_allocating():
    # pdcouple solve --method MSCM --delta 1/8 --m 4096: h = 1/32768, N = 3·32768 + 1 + 2·4096 + 2,
    # band l = u = m + 4; the LU work array alone is 9.76 GiB.
    n, band = 3 * 32768 + 1 + 2 * 4096 + 2, 4100
    with pytest.raises(InputError) as info:
        check_memory(n, band, band, "float64", "stable", environ={"PDCOUPLE_MAX_MEMORY": "12G"})
    error = info.value
    assert error.argument == "m"                              # the band dominates
    assert "PDCOUPLE_MAX_MEMORY" in error.rule and "GiB" in error.rule and "12.00 GiB" in error.rule
    needed = int(error.rule.split("PDCOUPLE_MAX_MEMORY=")[-1].split("G")[0])
    check_memory(n, band, band, "float64", "stable", environ={"PDCOUPLE_MAX_MEMORY": f"{needed}G"})


def test_many_unknowns_on_a_narrow_band_name_delta():
    with pytest.raises(InputError) as info:
        check_memory(10 ** 8, 1, 1, limit=GIB)
    assert info.value.argument == "delta"
    assert check_memory(1000, 1, 1, limit=GIB) == memory_estimate(1000, 1, 1)


@pytest.mark.parametrize("method, m, inv_h, delta_method", [("MSCM", 8, 8192, "stable"), ("MSCM", 128, 2048, "stable"),
                                                            ("VHCM", 32, 4096, "naive")])
def test_memory_estimate_bounds_a_measured_peak(method, m, inv_h, delta_method):
    """The estimate is above the traced peak of a real solve, and within a factor 4 of it."""
    from pdcouple import api
    api.solve(method=method, delta="1/4", m=2, delta_method=delta_method)      # imports, lambdify
    source = api.kernel_source(method=method, m=m)
    lower, upper = (int(v) for v in next(ln for ln in source.splitlines()
                                         if ln.startswith("LOWER")).split("=")[1].split(","))
    case = api.case(method=method, delta=f"{m}/{inv_h}", m=m, delta_method=delta_method)
    tracemalloc.start()
    try:
        result = api.solve(case)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = memory_estimate(result.dofs, lower, upper, "float64", delta_method)
    assert peak <= estimate <= 4 * peak


def test_cost_estimate_grows_with_every_variable():
    est = lambda **kw: exact_cost_estimate(**({"method": "MSCM", "unknowns": 3000, "pd_nodes": 1000, "m": 8,
                                               "arithmetic": "exact", "backend": "flint"} | kw))
    assert est(pd_nodes=2000) > 3 * est()                      # about quadratic in P
    assert est(m=16) > 4 * est()                               # at least m² in the bandwidth
    assert est(unknowns=30000) > est()
    assert est(arithmetic="float64", backend=None) == 0.0
    assert est(method="FDM") == pytest.approx(COST_MODEL["flint"].c_n * 3, rel=1e-12)
    assert est(backend="fraction") > est()
    assert est(arithmetic="mpmath", backend="mpmath", digits=2000) > est(arithmetic="mpmath", backend="mpmath")


def test_the_delta_1_256_exact_case_is_refused_with_what_would_pass():
    # pdcouple solve --arithmetic exact --delta 1/256 --m 8: h = 1/2048, P = 2048 + 17, N = 6163
    n, p, m = 6163, 2048 + 2 * 8 + 1, 8
    with pytest.raises(InputError) as info:
        check_cost("MSCM", n, p, m, "exact", limit=60, backend="flint")
    rule = info.value.rule
    assert info.value.argument == "delta" and "PDCOUPLE_MAX_SECONDS" in rule and "60 s" in rule
    estimate = exact_cost_estimate("MSCM", n, p, m, "exact", backend="flint")
    assert f"{estimate:.3g} s" in rule and estimate > 60
    # the suggestions hold: the coarser grid and the smaller m it names fit the limit, and are the
    # least change that does
    factor = int(rule.split("; h ")[1].split(" times larger")[0])
    assert factor == 2
    assert exact_cost_estimate("MSCM", n // factor, p // factor, m, "exact", backend="flint") <= 60
    smaller = int(rule.split("m ≤ ")[1].split(" ")[0])
    assert exact_cost_estimate("MSCM", n, p, smaller, "exact", backend="flint") <= 60
    assert exact_cost_estimate("MSCM", n, p, smaller + 1, "exact", backend="flint") > 60


def test_small_exact_cases_pass():
    # pdcouple solve --arithmetic exact --delta 1/64 --m 4: a second or less
    assert check_cost("MSCM", 779, 256 + 9, 4, "exact", environ={}) < 5
    assert check_cost("MSCM", 779, 256 + 9, 4, "float64", environ={}) == 0.0
    with pytest.raises(InputError, match="PDCOUPLE_MAX_SECONDS"):
        check_cost("MSCM", 779, 256 + 9, 4, "exact", environ={"PDCOUPLE_MAX_SECONDS": "9" * 5000})


def test_cost_backend_follows_python_flint(monkeypatch):
    import importlib.util
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "flint" else real(name, *a))
    assert limits.cost_backend("exact") == "fraction"
    assert limits.cost_backend("mpmath") == "mpmath" and limits.cost_backend("float64") is None
