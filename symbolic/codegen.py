"""Generate the numpy modules that assemble each method's banded system.

Stages, each with its input and output:

1. derive      (method, bc, variant, m)      → :class:`~symbolic.layouts.Layout` (``build_layout``)
2. describe    Layout                        → :class:`KernelSpec` (``kernel_spec``): exact coefficient table, the
               band widths, one diagonal slice per (row block, term, stencil offset) with all row/column
               positions as linear forms in the sizes (n1, nd, n2) (2P + 1 sizes for P ≥ 2 patches,
               docs/discretization.md: the module ``<key>_pP``, generated into the cache), the copy map, the size rules, and the
               signature (``symbolic.provenance``: generator sources, version, canonical inputs)
3. render      KernelSpec                    → module source text, stamped with its content hash (``render``)
4. write       text                          → ``numeric/_generated/<key>.py`` for shipped kernels
               (:func:`write_shipped`, :func:`check_shipped`), or a cache file keyed by the signature,
               written atomically (:func:`ensure_cached`)

A generated module needs only numpy. Its API (documented in its docstring): ``size``, ``bands``,
``values`` (coefficient values in any number type), ``banded`` (fill the ``scipy.linalg.solve_banded``
layout ``ab[u + i - j, j] = A[i, j]``), ``rhs`` (load vector), ``to_grid`` (grid values from the
unknowns), ``copy_nodes`` (grid node of each unknown), ``size_violation`` and the tables ``EXACT``,
``COEFF``, ``COPIES``, ``SIZE_RULES``. ``numeric.kernels.load_verified`` checks a module before it
runs it. :func:`check_generation` refuses inputs whose generation would take too long.
"""
from __future__ import annotations

import math
import os
import secrets
import tomllib
from pathlib import Path

from .errors import InputError
from .kernel_spec import GENERATOR, VERSION, KernelSpec, describe, signature
from .layouts import BCS, METHODS, build_layout
from .vocabulary import VARIANTS
from .names import cache_name, kernel_name
from .provenance import CONTENT_PREFIX, KernelMismatch, canonical_inputs, expected_signature, verify_source
from .render import render

__all__ = ["GENERATOR", "VERSION", "KernelSpec", "describe", "render", "signature", "generate", "is_shipped",
           "shipped_layouts", "write_shipped", "check_shipped", "source_checkout", "cache_dir", "cache_path",
           "atomic_write", "ensure_cached", "estimate_seconds", "check_generation"]

SHIPPED_M = tuple(range(1, 9))
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "numeric" / "_generated"
INIT_TEXT = '''"""Committed generated assembly modules (see symbolic.codegen). DO NOT EDIT.

Importing a module of this package by name (``import pdcouple.numeric._generated.fdm_mixed``) goes
through ``numeric.kernels.VerifiedFinder``: the file's bytes are verified (content hash and
signature) and only those bytes are executed, as ``numeric.kernels.load_verified`` does. The
package path is empty, so the plain file finder never imports a file unverified.
"""
from pdcouple.numeric.kernels import install_finder

__path__ = []
install_finder()
'''

# Measured generation times (stages 1–3, seconds, `generate` in a fresh process on the reference
# machine) as (m, seconds): the estimate interpolates them on log–log axes and extrapolates with the
# last slope. MDCM and MSCM grow like m^1.3 (2m + 1 slices; the header's Taylor error term of the
# m-point trapezoid, whose centre weight has a denominator of about 0.43 m digits); VHCM like m^3
# and faster (m stencils with their error terms, an (m + 1) × (2m + 1) table); PD has VHCM's family of
# stencils and table, and is taken to cost the same. FDM has no m.
GENERATION_TIMES = {
    "FDM": ((1, 0.01),),
    "MDCM": ((1, 0.01), (128, 0.05), (512, 0.62), (2048, 2.49), (8192, 15.3)),
    "MSCM": ((1, 0.02), (128, 0.06), (512, 0.47), (2048, 2.87), (8192, 18.8)),
    "VHCM": ((1, 0.02), (32, 0.09), (64, 0.40), (128, 1.38), (192, 3.31), (256, 6.89), (320, 16.3), (384, 37.6)),
    "PD": ((1, 0.02), (32, 0.09), (64, 0.40), (128, 1.38), (192, 3.31), (256, 6.89), (320, 16.3), (384, 37.6)),
}
GENERATION_BUDGET = 15.0   # seconds on the reference machine: the most one kernel may cost to generate


def estimate_seconds(method: str, m: int) -> float:
    """Estimated generation time of (method, m) on the reference machine (:data:`GENERATION_TIMES`)."""
    table = GENERATION_TIMES[method]
    if len(table) == 1:
        return table[0][1]
    x = math.log(max(m, 1))
    pts = [(math.log(mm), math.log(t)) for mm, t in table]
    (x0, y0), (x1, y1) = next(((a, b) for a, b in zip(pts, pts[1:]) if x <= b[0]), (pts[-2], pts[-1]))
    return math.exp(y0 + (y1 - y0) * (x - x0) / (x1 - x0))


def largest_m(method: str) -> int | None:
    """The largest m whose estimate is within :data:`GENERATION_BUDGET` (None: every m)."""
    if len(GENERATION_TIMES[method]) == 1:
        return None
    lo, hi = 1, 2
    while estimate_seconds(method, hi) <= GENERATION_BUDGET:
        lo, hi = hi, 2 * hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if estimate_seconds(method, mid) <= GENERATION_BUDGET else (lo, mid)
    return lo


def check_generation(method: str, m: int, argument: str = "--m") -> None:
    """InputError(argument) when generating (method, m) would exceed :data:`GENERATION_BUDGET`."""
    if method not in GENERATION_TIMES:
        raise InputError("--method", f"unknown method {method!r}; choose from {', '.join(METHODS)}")
    seconds = estimate_seconds(method, m)
    if seconds > GENERATION_BUDGET:
        raise InputError(argument, f"generating the {method} kernel with m = {m} would take about {seconds:,.0f} s "
                                   f"(limit {GENERATION_BUDGET:.0f} s); the largest m accepted for {method} is "
                                   f"{largest_m(method)}")


def is_shipped(method: str, m: int, patches: int = 1) -> bool:
    """Whether the kernel of (method, m) is committed under numeric/_generated (one patch only: the
    kernels of several patches, docs/discretization.md, are generated into the cache on demand)."""
    return patches == 1 and (method == "FDM" or m in SHIPPED_M)


def generate(method: str, bc: str, m: int, variant: str = "text", cached: bool | None = None,
             patches: int = 1) -> str:
    """The module text; ``cached`` (default: not shipped) words the header for the cache."""
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    cached = not is_shipped(method, m, patches) if cached is None else cached
    return render(describe(build_layout(method, bc, m, variant, patches)), cached=cached)


def shipped_layouts():
    """The kernels committed under numeric/_generated: FDM, and every other method and variant for m = 1..8."""
    for bc in BCS:
        yield build_layout("FDM", bc, 1)
        for method in METHODS[1:]:
            for variant in (VARIANTS if method == "MSCM" else ("text",)):
                for m in SHIPPED_M:
                    yield build_layout(method, bc, m, variant)


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and ``os.replace``.

    The temporary file is created with mode 0o666 minus the umask (``os.open`` applies it), as any
    file the user writes: 0o644 under umask 022 (``mkstemp`` would leave 0o600).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{secrets.token_hex(8)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.lexists(tmp):
            os.unlink(tmp)
        raise


def _without_version(text: str) -> str:
    """The text without the lines that name the sympy version and the content hash that covers them."""
    return "\n".join(line for line in text.splitlines()
                     if not line.startswith(CONTENT_PREFIX.decode()) and ("sympy" not in line or "Generated by" not in line))


def write_shipped(directory: Path | None = None) -> list[Path]:
    """Write the committed modules (and the package's __init__.py) that differ; the paths written."""
    directory = Path(directory) if directory is not None else SHIPPED_DIR
    written = []
    for layout in shipped_layouts():
        path = directory / f"{layout.key}.py"
        text = render(describe(layout))
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            atomic_write(path, text)
            written.append(path)
    init = directory / "__init__.py"
    if not init.exists() or init.read_text(encoding="utf-8") != INIT_TEXT:
        atomic_write(init, INIT_TEXT)
        written.append(init)
    return written


def check_shipped(directory: Path | None = None) -> list[str]:
    """Problems of the committed modules: 'missing', 'stale' (other text than the generator writes now, the
    sympy version aside), 'corrupt' (fails verification) or 'unexpected' NAME.py."""
    directory = Path(directory) if directory is not None else SHIPPED_DIR
    problems, expected = [], {"__init__.py"}
    for layout in shipped_layouts():
        path = directory / f"{layout.key}.py"
        expected.add(path.name)
        if not path.exists():
            problems.append(f"missing {path.name}")
            continue
        spec = describe(layout)
        data = path.read_bytes()
        if _without_version(data.decode("utf-8", "replace")) != _without_version(render(spec)):
            problems.append(f"stale {path.name}")
            continue
        try:
            verify_source(data, layout.method, layout.bc, layout.m, layout.variant, spec.digest)
        except KernelMismatch:
            problems.append(f"corrupt {path.name}")
    init = directory / "__init__.py"
    if not init.exists() or init.read_text(encoding="utf-8") != INIT_TEXT:
        problems.append("stale __init__.py" if init.exists() else "missing __init__.py")
    for path in sorted(directory.glob("*.py")):
        if path.name not in expected:
            problems.append(f"unexpected {path.name}")
    return problems


def source_checkout(directory: Path | None = None) -> bool:
    """Whether ``directory`` (default numeric/_generated) sits in a source tree whose pyproject.toml,
    two levels up, names pdcouple (an installed package has none there)."""
    pyproject = Path(directory if directory is not None else SHIPPED_DIR).resolve().parent.parent / "pyproject.toml"
    try:
        return tomllib.loads(pyproject.read_text(encoding="utf-8")).get("project", {}).get("name") == "pdcouple"
    except (OSError, ValueError):
        return False


def cache_dir() -> Path:
    """``$PDCOUPLE_CACHE/generated``; default ``$XDG_CACHE_HOME/pdcouple`` or ``~/.cache/pdcouple``."""
    root = os.environ.get("PDCOUPLE_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "pdcouple")
    return Path(root) / "generated"


def cache_path(method: str, bc: str, m: int, variant: str = "text", directory: Path | None = None,
               patches: int = 1) -> Path:
    """Where the cache keeps the module for these inputs: named by the kernel and its signature."""
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    return (cache_dir() if directory is None else Path(directory)) / cache_name(
        method, bc, m, variant, expected_signature(method, bc, m, variant, patches=patches), patches)


def _verifies(path: Path, method: str, bc: str, m: int, variant: str, patches: int = 1) -> bool:
    try:
        verify_source(path.read_bytes(), method, bc, m, variant, patches=patches)
        return True
    except (OSError, KernelMismatch):
        return False


def ensure_cached(method: str, bc: str, m: int, variant: str = "text", directory: Path | None = None,
                  force: bool = False, patches: int = 1) -> Path:
    """Path of a module for these inputs that verifies: without ``directory``, the shipped one if it
    verifies; else the entry of the cache (``directory``, default :func:`cache_dir`), (re)generated
    atomically when it is missing, does not verify, or ``force``. OSError when the cache is unusable;
    InputError when generating would take too long (:func:`check_generation`)."""
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    shipped = SHIPPED_DIR / f"{kernel_name(method, bc, m, variant, patches)}.py"
    if (directory is None and not force and shipped.is_file()
            and _verifies(shipped, method, bc, m, variant, patches)):
        return shipped
    path = cache_path(method, bc, m, variant, directory, patches)
    if force or not _verifies(path, method, bc, m, variant, patches):
        check_generation(method, m, argument="m")
        atomic_write(path, generate(method, bc, m, variant, cached=True, patches=patches))
    return path
