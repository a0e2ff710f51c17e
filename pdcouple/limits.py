"""Resource limits: refuse a run before it allocates or computes more than the machine allows.

Three guards, each a pure function of numbers known before anything is assembled, each refusal
an :class:`~pdcouple.symbolic.errors.InputError` naming the field to change and the variable that
raises the limit. Plain Python (no numpy), read from the environment at every call.

Size — :func:`check_unknowns`: at most ``PDCOUPLE_MAX_UNKNOWNS`` unknowns in float64 (default
:data:`MAX_UNKNOWNS`), ``PDCOUPLE_MAX_EXACT_UNKNOWNS`` in exact and mpmath arithmetic (default
:data:`MAX_EXACT_UNKNOWNS`).

Memory — :func:`check_memory`: the peak bytes of one solve (FDM reference and coupled system) of
N unknowns whose band has B = lower + upper + 1 diagonals (the ``scipy.linalg.solve_banded``
layout of the kernels) is

    peak ≈ slot · N (k_band · B + k_vector)                     (:data:`MEMORY_FACTORS`)

with slot = 8 bytes for float64. k_band counts the band-sized arrays alive at once: the matrix
and the LU work array of 2·lower + upper + 1 rows; ``numeric`` factors a band with
max(lower, upper) ≥ :data:`WHOLE_BAND_FROM` whole (k_band ≈ 3.5 measured), a narrower one
after condensing its tridiagonal runs (k_band ≈ 2). k_vector counts the O(N) vectors (loads,
solutions, double-double residuals: about 25 doubles per unknown). The factors are rounded up
from the measured maxima, so the estimate is an upper bound within about 1.1–1.3 of the
measured peak. For exact and mpmath arithmetic the slot is one byte and the factors are bytes
per band slot (object pointers, sparse row dicts) and per unknown. Limit: ``PDCOUPLE_MAX_MEMORY``
bytes (a K, M, G or T suffix multiplies by 1024, 1024², …), default :data:`MEMORY_FRACTION` of
the physical memory (``os.sysconf``).

Time — :func:`check_cost`: exact rational elimination (python-flint ``fmpq`` when installed,
else ``fractions.Fraction``) and mpmath elimination run in Python, one operation at a time. With
P the nodes of the peridynamic region [a − δ, b + δ] (P = (b − a)/h + 2m + 1) and N the unknowns,

    t ≈ (c_pd · (P / 1000)^α · m^β + c_n · (N / 1000)) · (1 + digits / d₀)      seconds

(:data:`COST_MODEL`; the digits factor for mpmath only). Why this form: the peridynamic rows
are wide (bandwidth ≈ m), so each eliminated column costs about m² operations, and in rationals
the entries grow with the number of elimination steps across the region (pivots are ratios of
leading minors), so the region costs more than P² and more than m² (wider minors have longer
entries, and multiplying long numbers costs more than linear in their length); the tridiagonal
finite-difference rows add a cost linear in N. Measured: α ≈ 2.5, β ≈ 2.9 for rationals
(python-flint and fractions alike, fractions 2.2 times slower), α ≈ 1.5, β ≈ 2.2 for mpmath.
Limit: ``PDCOUPLE_MAX_SECONDS`` (default :data:`MAX_SECONDS`). The refusal states the estimate
and what would pass: the coarser grid at the same m, and the largest m on the same grid.

The constants were measured with ``benchmarks/bench_exact_cost.py`` and
``benchmarks/bench_memory.py`` on the project machine (2 cores, python-flint 0.9); they are
estimates: a loaded or faster machine differs by a factor of about 2.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

from pdcouple.symbolic.errors import InputError

MAX_UNKNOWNS = 20_000_000
MAX_EXACT_UNKNOWNS = 200_000
MAX_SECONDS = 60
MEMORY_FRACTION = 0.5
FALLBACK_MEMORY = 8 * 2 ** 30            # when the physical memory cannot be read
MAX_DIGITS = 18                          # longest accepted value of a limit variable (< 2⁶³)
LIMIT_VARIABLES = {"float64": "PDCOUPLE_MAX_UNKNOWNS", "exact": "PDCOUPLE_MAX_EXACT_UNKNOWNS",
                   "mpmath": "PDCOUPLE_MAX_EXACT_UNKNOWNS"}
MEMORY_VARIABLE, SECONDS_VARIABLE = "PDCOUPLE_MAX_MEMORY", "PDCOUPLE_MAX_SECONDS"
UNITS = {"": 1, "K": 2 ** 10, "M": 2 ** 20, "G": 2 ** 30, "T": 2 ** 40}


@dataclass(frozen=True)
class MemoryFactors:
    """peak ≈ slot · N (k_band · B + k_vector) bytes; ``slot`` = 8 for float64 arrays, 1 when the
    factors are already bytes per slot (Python objects)."""

    k_band: float
    k_vector: float
    slot: int = 8


@dataclass(frozen=True)
class CostModel:
    """t ≈ (c_pd (P/1000)^α m^β + c_n (N/1000)) (1 + digits/d₀) seconds; ``digits_scale`` d₀ or None."""

    c_pd: float
    alpha: float
    beta: float
    c_n: float
    digits_scale: float | None = None


# benchmarks/bench_memory.py: tracemalloc peak of one solve (reference + coupled), MSCM, MDCM, VHCM,
# stable and naive Δ, m = 2 … 512, N = 7·10³ … 8·10⁵. Measured peak / (8 N): narrow bands
# 29 (MDCM m = 2, B = 6) … 152 (MSCM m = 32, B = 73); whole bands 3.52 B … 3.65 B. The factors
# below bound every point, by 1.05–1.35. The naive and stable paths peak alike (within 5 %).
# Exact and mpmath (bench_exact_cost.py, peak RSS less the interpreter's ~105 MB): 100–830 bytes
# per band slot for rationals (they grow with P; 830 at the largest run under MAX_SECONDS),
# 100–360 for mpmath at 50–2000 digits.
WHOLE_BAND_FROM = 64                     # numeric.segmented.SEGMENT_MIN_CHAIN
MEMORY_FACTORS = {
    ("float64", "narrow"): MemoryFactors(k_band=2.0, k_vector=24.0),
    ("float64", "whole"): MemoryFactors(k_band=3.8, k_vector=24.0),
    ("exact", None): MemoryFactors(k_band=1000.0, k_vector=2000.0, slot=1),
    ("mpmath", None): MemoryFactors(k_band=400.0, k_vector=2000.0, slot=1),
}
# benchmarks/bench_exact_cost.py (python-flint 0.9, 2 cores): total time of one solve (FDM
# reference + coupled), MSCM, mixed BC, u = x⁴, m = 2 … 32, 1/h = 64 … 4096 (P = 69 … 4101),
# N = 199 … 12 295, bars ℓ = 3, 9, 17 (N at fixed P), mpmath at 50, 400, 2000 digits; least
# squares on the relative error: rms 20 % (flint, 25 points), 14 % (fractions, 16), 24 % (mpmath,
# 15); worst point 37 %, 33 %, 47 %. E.g. flint δ = 1/256, m = 8: measured 54 s, model 61 s.
COST_MODEL = {
    "flint": CostModel(c_pd=0.02736, alpha=2.48, beta=2.84, c_n=0.1028),
    "fraction": CostModel(c_pd=0.0609, alpha=2.46, beta=2.92, c_n=0.1605),
    "mpmath": CostModel(c_pd=0.003169, alpha=1.54, beta=2.20, c_n=0.07671, digits_scale=200.0),
}


def _env_number(variable: str, environ, default: int, what: str, units: bool = False) -> int:
    """A positive integer from the environment: digits (``_`` separators allowed), at most
    :data:`MAX_DIGITS` of them, with a K/M/G/T suffix when ``units``; else one-line InputError."""
    environ = os.environ if environ is None else environ
    raw = environ.get(variable)
    if raw is None or not raw.strip():
        return default
    text = raw.strip().replace("_", "")
    factor = 1
    if units and text[-1:].upper() in UNITS:
        factor, text = UNITS[text[-1].upper()], text[:-1]
    shown = raw if len(raw) <= 40 else raw[:20] + f"… ({len(raw)} characters)"
    suffix = " with an optional K, M, G or T suffix" if units else ""
    if not (text.isascii() and text.isdigit()) or len(text) > MAX_DIGITS or int(text) < 1:
        raise InputError(variable, f"must be a positive integer {what} of at most {MAX_DIGITS} digits{suffix}, "
                                   f"got {shown!r}")
    return int(text) * factor


def max_unknowns(arithmetic: str = "float64", environ=None) -> int:
    """The largest system :func:`check_unknowns` accepts (``PDCOUPLE_MAX_UNKNOWNS`` for float64,
    ``PDCOUPLE_MAX_EXACT_UNKNOWNS`` for exact and mpmath: rational elimination grows faster than N)."""
    variable = LIMIT_VARIABLES.get(arithmetic, "PDCOUPLE_MAX_UNKNOWNS")
    default = MAX_UNKNOWNS if variable == "PDCOUPLE_MAX_UNKNOWNS" else MAX_EXACT_UNKNOWNS
    return _env_number(variable, environ, default, "number of unknowns")


def check_unknowns(unknowns: int, arithmetic: str = "float64", limit: int | None = None,
                   argument: str = "delta", what: str = "", environ=None) -> None:
    """Raise InputError when a system of ``unknowns`` unknowns exceeds the limit (:func:`max_unknowns`)."""
    limit = max_unknowns(arithmetic, environ) if limit is None else limit
    if unknowns > limit:
        variable = LIMIT_VARIABLES.get(arithmetic, "PDCOUPLE_MAX_UNKNOWNS")
        raise InputError(argument, f"{what + ' ' if what else ''}the system would have {unknowns} unknowns, more than "
                                   f"the limit of {limit} for {arithmetic} arithmetic (raise it with {variable}=N, "
                                   f"or use a larger δ or smaller m)")


def physical_memory() -> int | None:
    """Bytes of physical memory (``os.sysconf``), None where it cannot be read."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def max_memory(environ=None) -> int:
    """The memory limit in bytes: ``PDCOUPLE_MAX_MEMORY``, else MEMORY_FRACTION of physical memory."""
    total = physical_memory()
    default = int(MEMORY_FRACTION * total) if total else FALLBACK_MEMORY
    return _env_number(MEMORY_VARIABLE, environ, default, "number of bytes", units=True)


def _factors(arithmetic: str, lower: int, upper: int) -> MemoryFactors:
    if arithmetic == "float64":
        return MEMORY_FACTORS[("float64", "whole" if max(lower, upper) >= WHOLE_BAND_FROM else "narrow")]
    return MEMORY_FACTORS[("mpmath" if arithmetic == "mpmath" else "exact", None)]


def memory_estimate(unknowns: int, lower: int, upper: int, arithmetic: str = "float64",
                    delta_method: str | None = "stable") -> int:
    """Estimated peak bytes of solving one banded system (module docstring, "Memory").
    ``delta_method`` ("stable" or "naive") is accepted for float64; both paths peak alike."""
    f = _factors(arithmetic, lower, upper)
    return int(math.ceil(f.slot * unknowns * (f.k_band * (lower + upper + 1) + f.k_vector)))


def _bytes(n: float) -> str:
    for unit, size in (("TiB", 2 ** 40), ("GiB", 2 ** 30), ("MiB", 2 ** 20), ("KiB", 2 ** 10)):
        if n >= size:
            return f"{n / size:.2f} {unit}"
    return f"{int(n)} B"


def check_memory(unknowns: int, lower: int, upper: int, arithmetic: str = "float64",
                 delta_method: str | None = "stable", limit: int | None = None, argument: str | None = None,
                 what: str = "", environ=None) -> int:
    """Raise InputError when :func:`memory_estimate` exceeds the limit (:func:`max_memory`); else
    return the estimate. The error names ``m`` when the band dominates the estimate, ``delta``
    when the number of unknowns does (unless ``argument`` is given)."""
    estimate = memory_estimate(unknowns, lower, upper, arithmetic, delta_method)
    limit = max_memory(environ) if limit is None else limit
    if estimate <= limit:
        return estimate
    f = _factors(arithmetic, lower, upper)
    band = lower + upper + 1
    if argument is None:
        argument = "m" if f.k_band * band > f.k_vector else "delta"
    raise InputError(argument, f"{what + ' ' if what else ''}solving {unknowns} unknowns with a band of {band} "
                               f"diagonals in {arithmetic} would need about {_bytes(estimate)}, more than the limit "
                               f"of {_bytes(limit)} (raise it with {MEMORY_VARIABLE}=BYTES, e.g. "
                               f"{MEMORY_VARIABLE}={-(-estimate // 2 ** 30)}G, or use a larger δ or smaller m)")


def cost_backend(arithmetic: str) -> str | None:
    """'flint' or 'fraction' (exact, by whether python-flint is importable), 'mpmath', or None (float64)."""
    if arithmetic == "mpmath":
        return "mpmath"
    if arithmetic != "exact":
        return None
    import importlib.util
    return "flint" if importlib.util.find_spec("flint") is not None else "fraction"


def _seconds(model: CostModel, unknowns: float, pd_nodes: float, m: int, digits: int) -> float:
    factor = 1.0 + digits / model.digits_scale if model.digits_scale else 1.0
    region = model.c_pd * (pd_nodes / 1000.0) ** model.alpha * m ** model.beta if pd_nodes else 0.0
    return (region + model.c_n * unknowns / 1000.0) * factor


def exact_cost_estimate(method: str, unknowns: int, pd_nodes: int, m: int, arithmetic: str = "exact",
                        digits: int = 50, backend: str | None = None) -> float:
    """Estimated seconds of one exact or mpmath run (module docstring, "Time"); 0.0 for float64.

    ``pd_nodes`` is P = (b − a)/h + 2m + 1 (0 for FDM, which has no peridynamic region);
    ``unknowns`` the coupled system's size N. ``backend`` overrides :func:`cost_backend`.
    """
    backend = backend or cost_backend(arithmetic)
    if backend is None:
        return 0.0
    return _seconds(COST_MODEL[backend], unknowns, pd_nodes if method != "FDM" else 0, m, digits)


def max_seconds(environ=None) -> int:
    """The time limit of :func:`check_cost`: ``PDCOUPLE_MAX_SECONDS``, default MAX_SECONDS."""
    return _env_number(SECONDS_VARIABLE, environ, MAX_SECONDS, "number of seconds")


def _largest_passing(model: CostModel, unknowns, pd_nodes, m, digits, limit) -> tuple[int | None, int | None]:
    """(k, m'): the smallest coarsening 2^k of the grid (P and N halved k times) that fits at this
    m, and the largest m' < m that fits on this grid (None where nothing fits)."""
    k = next((k for k in range(1, 64) if _seconds(model, unknowns / 2 ** k, pd_nodes / 2 ** k, m, digits) <= limit),
             None)
    fits = [j for j in range(1, m) if _seconds(model, unknowns, pd_nodes, j, digits) <= limit]
    return k, (max(fits) if fits else None)


def check_cost(method: str, unknowns: int, pd_nodes: int, m: int, arithmetic: str = "exact", digits: int = 50,
               limit: float | None = None, argument: str = "delta", what: str = "", environ=None,
               backend: str | None = None) -> float:
    """Raise InputError when :func:`exact_cost_estimate` exceeds the limit (:func:`max_seconds`);
    else return the estimate. The message gives the estimate and what would pass."""
    backend = backend or cost_backend(arithmetic)
    estimate = exact_cost_estimate(method, unknowns, pd_nodes, m, arithmetic, digits, backend)
    limit = max_seconds(environ) if limit is None else limit
    if estimate <= limit:
        return estimate
    model = COST_MODEL[backend]
    k, smaller_m = _largest_passing(model, unknowns, pd_nodes if method != "FDM" else 0, m, digits, limit)
    passing = []
    if k is not None:
        coarser = f"h {2 ** k} times larger (about {pd_nodes // 2 ** k} peridynamic nodes, {unknowns // 2 ** k} unknowns)"
        passing.append(coarser + (f" at m = {m}" if method != "FDM" and pd_nodes else ""))
    if smaller_m is not None and method != "FDM":
        passing.append(f"m ≤ {smaller_m} on this grid")
    hint = f"; {' or '.join(passing)} would pass" if passing else ""
    where = f"{pd_nodes} peridynamic nodes, m = {m}, " if method != "FDM" and pd_nodes else ""
    name = {"flint": "exact (python-flint)", "fraction": "exact (fractions)", "mpmath": f"mpmath:{digits}"}[backend]
    raise InputError(argument, f"{what + ' ' if what else ''}the {name} solve is estimated at {estimate:.3g} s "
                               f"({where}{unknowns} unknowns), more than the limit of {limit:g} s (raise it with "
                               f"{SECONDS_VARIABLE}=N, or use float64 arithmetic){hint}")
