"""Generate the numpy modules that assemble each method's banded system.

Stages, each with its input and output:

1. derive      (method, bc, variant, m)      → :class:`~symbolic.layouts.Layout` (``build_layout``)
2. describe    Layout                        → :class:`KernelSpec`: exact coefficient table, the
               band widths, and one diagonal slice per (row block, term, stencil offset), with all
               row/column positions as linear forms in the sizes (n1, nd, n2)
3. render      KernelSpec                    → module source text (:func:`render`)
4. write       text                          → ``numeric/_generated/<key>.py`` for shipped kernels
               (:func:`write_shipped`, :func:`check_shipped`), or a cache file keyed by the signature,
               written atomically (:func:`ensure_cached`)

A generated module needs only numpy. Its API (documented in its docstring): ``size``, ``bands``,
``values`` (coefficient values in any number type), ``banded`` (fill the ``scipy.linalg.solve_banded``
layout ``ab[u + i - j, j] = A[i, j]``), ``rhs`` (load vector), ``to_grid`` (grid values from the
unknowns) and the tables ``EXACT`` and ``COEFF``.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import sympy as sp

from .layouts import BCS, METHODS, Layout, build_layout
from .printing import exact_pair, float_literal, linear_code

GENERATOR = "symbolic.codegen"
VERSION = "2"
SHIPPED_M = tuple(range(1, 9))
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "numeric" / "_generated"
SCALE_NAMES = ("1", "E/h", "E/h**2", "K/h", "K/h**2")


def _scale_id(coefficient: str, derivative: int) -> int:
    return {("1", 0): 0, ("E", 1): 1, ("E", 2): 2, ("K", 1): 3, ("K", 2): 4}[(coefficient, derivative)]


def _add(*forms):
    return tuple(sum(parts) for parts in zip(*forms))


def _neg(form):
    return tuple(-c for c in form)


@dataclass(frozen=True)
class Slice:
    """ab[diag, col : col + count] = V[coef]: one stencil weight along one row block.

    With ``clip`` (the index of a :class:`ClipOp`), the rows that op handles are left out.
    """

    diag: int
    col: tuple[int, int, int, int]
    count: tuple[int, int, int, int]
    coef: int
    clip: int | None = None


@dataclass(frozen=True)
class ClipOp:
    """Rows of a block whose one-sided window would leave its copy use shifted windows.

    ``side`` "first": the first c = min(max(0, reach), count) rows, row t shifted by reach − t nodes
    into the copy; "last": the last c rows, row t shifted by −(reach − (count − 1 − t)). ``shifts``
    maps a signed shift to the (offset, coefficient index) pairs of that stencil.
    """

    index: int
    side: str
    diag: int
    col: tuple[int, int, int, int]
    count: tuple[int, int, int, int]
    reach: tuple[int, int, int, int]
    shifts: tuple[tuple[int, tuple[tuple[int, int], ...]], ...]


@dataclass(frozen=True)
class FamilyOp:
    """Variable-horizon rows (VHCM): V[table[q(k), o + m]] on diagonal diag(o), q(k) = min(k - n1, m, n1 + nd - k)."""

    row: tuple[int, int, int, int]
    first: tuple[int, int, int, int]
    count: tuple[int, int, int, int]
    col: tuple[int, int, int, int]
    table: tuple[tuple[int, ...], ...]


@dataclass(frozen=True)
class RhsOp:
    kind: str
    row: tuple[int, int, int, int]
    first: tuple[int, int, int, int]
    count: tuple[int, int, int, int]


@dataclass(frozen=True)
class BlockSpec:
    title: str
    equation: str
    formula: str
    nodes: str
    slices: tuple[Slice, ...]
    family: FamilyOp | None
    clips: tuple[ClipOp, ...] = ()


@dataclass(frozen=True)
class KernelSpec:
    layout: Layout
    coefficients: tuple[tuple[sp.Rational, int], ...]
    lower: int
    upper: int
    copy_starts: tuple[tuple[str, tuple, tuple, tuple], ...]
    blocks: tuple[BlockSpec, ...]
    rhs: tuple[RhsOp, ...]
    total: tuple[int, int, int, int]
    signature: str


def signature(layout: Layout) -> str:
    text = f"{GENERATOR} {VERSION}\n{layout.canonical()}"
    return hashlib.sha256(text.encode()).hexdigest()


def describe(layout: Layout) -> KernelSpec:
    """Stage 2: positions as linear forms; every diagonal offset must be a constant."""
    starts, dof = {}, (0, 0, 0, 0)
    copy_rows = []
    for c in layout.copies:
        first, last = c.first.vector(), c.last.vector()
        size = _add(last, _neg(first), (0, 0, 0, 1))
        starts[c.name] = (dof, first)
        copy_rows.append((c.name, dof, first, size))
        dof = _add(dof, size)
    table: dict[tuple[sp.Rational, int], int] = {}

    def coef_id(value, scale):
        return table.setdefault((sp.Rational(value), scale), len(table))

    diags, blocks, rhs, row, nclip = [], [], [], (0, 0, 0, 0), 0
    copies = {c.name: c for c in layout.copies}
    for block in layout.rows:
        first, last = block.first.vector(), block.last.vector()
        count = _add(last, _neg(first), (0, 0, 0, 1))
        slices, family, clips = [], None, []
        for term in block.terms:
            cstart, cfirst = starts[term.copy]
            col0 = _add(cstart, first, _neg(cfirst))
            scale = _scale_id(term.coefficient, term.derivative)
            diag_base = _add(row, _neg(col0))
            if any(diag_base[:3]):
                raise AssertionError(f"{layout.key}: block {block.title} is not on fixed diagonals")
            if term.family:
                m = len(term.family)
                ids = tuple(tuple(coef_id(term.factor * s.weights[s.offsets.index(o)], scale)
                                  if abs(o) <= s.horizon else -1 for o in range(-m, m + 1))
                            for s in term.family)
                family = FamilyOp(row, first, count, col0, ((-1,) * (2 * m + 1),) + ids)
                diags.extend(diag_base[3] - o for o in range(-m, m + 1))
                continue
            clip = None
            if term.clip:
                lo, hi = term.offset_range
                if lo < 0 < hi:
                    raise AssertionError("only one-sided stencils are clipped")
                width, side = hi - lo, "first" if lo < 0 else "last"
                shifts = []
                for shift in range(1, width + 1) if side == "first" else range(-width, 0):
                    st = term.shifted(shift)
                    shifts.append((shift, tuple((o, coef_id(term.factor * w, scale))
                                                for o, w in zip(st.offsets, st.weights))))
                    diags.extend(diag_base[3] - o for o in st.offsets)
                clip = nclip
                reach = (_add(copies[term.copy].first.vector(), (0, 0, 0, -lo), _neg(first)) if side == "first"
                         else _add(last, (0, 0, 0, hi), _neg(copies[term.copy].last.vector())))
                clips.append(ClipOp(nclip, side, diag_base[3], col0, count, reach, tuple(shifts)))
                nclip += 1
            for o, w in zip(term.stencil.offsets, term.stencil.weights):
                d = diag_base[3] - o
                slices.append(Slice(d, _add(col0, (0, 0, 0, o)), count, coef_id(term.factor * w, scale), clip))
                diags.append(d)
        blocks.append(BlockSpec(block.title, block.equation, block.formula,
                                f"{block.first} .. {block.last}", tuple(slices), family, tuple(clips)))
        if block.rhs != "0":
            rhs.append(RhsOp(block.rhs, row, first, count))
        row = _add(row, count)
    if row != dof:
        raise AssertionError(f"{layout.key}: {row} rows for {dof} unknowns")
    lower, upper = max(max(diags), 0), max(-min(diags), 0)
    coefficients = tuple(sorted(table, key=table.get))
    return KernelSpec(layout, coefficients, lower, upper, tuple(copy_rows), tuple(blocks), tuple(rhs), dof,
                      signature(layout))


def _header(spec: KernelSpec) -> str:
    lay = spec.layout
    variant = f", {lay.variant} variant" if lay.method == "MSCM" else ""
    m_text = f", m = δ/h = {lay.m}" if lay.method != "FDM" else ""
    lines = [
        f"# Generated by {GENERATOR} {VERSION} (sympy {sp.__version__}). DO NOT EDIT.",
        f'"""{lay.method}, {lay.bc} boundary conditions{variant}{m_text}: banded assembly.',
        "",
        f"Generated by {GENERATOR} version {VERSION} with sympy {sp.__version__}; DO NOT EDIT.",
        "Regenerate with `pdcouple codegen`; `pdcouple codegen --check` fails when this file is stale.",
        f"Inputs: method={lay.method} bc={lay.bc} variant={lay.variant} m={lay.m}",
        f"Signature: sha256:{spec.signature}",
        "",
        "Unknowns, in order (eqs. 32, 49): grid node k = first + local index, sizes n1 = a/h, nd = (b - a)/h,",
        "n2 = (ℓ - b)/h, n = n1 + nd + n2, K = κδ²/2 (= E for κ = 2E/δ², eq. 9):",
    ]
    for name, _, first, size in spec.copy_starts:
        desc = next(c.description for c in lay.copies if c.name == name)
        lines.append(f"  u_{name}: {desc}, nodes {linear_code(first)} .. {linear_code(_add(first, size, (0, 0, 0, -1)))}")
    lines.append("Rows, in order (one per node):")
    for b in spec.blocks:
        lines.append(f"  [{b.nodes}] {b.formula}    ({b.title}, eq. {b.equation})")
    lines.append("Stencils (weights × h^-derivative):")
    seen = set()
    for block in lay.rows:
        for term in block.terms:
            for s in term.stencils:
                if s.derivative and s.name not in seen:
                    seen.add(s.name)
                    lines.append(f"  {s}")
    lines.append('"""')
    return "\n".join(lines)


def render(spec: KernelSpec) -> str:
    """Stage 3: the module source."""
    lay = spec.layout
    exact = ",\n    ".join(f"{exact_pair(v)}" for v, _ in spec.coefficients)
    floats = ",\n    ".join(f"{float_literal(v)}" for v, _ in spec.coefficients)
    scale_of = ", ".join(str(s) for _, s in spec.coefficients)
    out = [_header(spec), "import numpy as np", "",
           f'METHOD = "{lay.method}"', f'BC = "{lay.bc}"', f'VARIANT = "{lay.variant}"', f"M = {lay.m}",
           f'SIGNATURE = "{spec.signature}"', f"LOWER, UPPER = {spec.lower}, {spec.upper}",
           f"SCALES = {SCALE_NAMES!r}",
           "# EXACT[i] = (numerator, denominator) of COEFF[i]; entry i is COEFF[i] * SCALES[SCALE_OF[i]].",
           f"EXACT = (\n    {exact},\n)",
           f"COEFF = np.array([\n    {floats},\n])",
           f"SCALE_OF = ({scale_of},)", ""]
    for b in spec.blocks:
        for c in b.clips:
            table = ",\n    ".join(f"{shift}: {pairs}" for shift, pairs in c.shifts)
            out += [f"# CLIP{c.index}[shift]: (offset, coefficient index) of the window moved by shift nodes",
                    f"# into the copy, for rows of '{b.title}' next to an end of the bar.",
                    f"CLIP{c.index} = {{\n    {table},\n}}", ""]
    families = [b.family for b in spec.blocks if b.family]
    if families:
        rows = ",\n    ".join(str(r) for r in families[0].table)
        out += ["# FAMILY[q][o + M]: coefficient index of offset o for node horizon q h (-1: none).",
                f"FAMILY = np.array([\n    {rows},\n])", ""]
    out += [
        "",
        "def size(n1, nd, n2):",
        '    """Number of unknowns (= rows)."""',
        f"    n = n1 + nd + n2",
        f"    return {linear_code(spec.total)}",
        "",
        "",
        "def bands(n1, nd, n2):",
        '    """(lower, upper) bandwidths."""',
        "    return LOWER, UPPER",
        "",
        "",
        "def values(one, E, h, K, exact=None):",
        '    """Entry values V[i] in the number type of the arguments (float, Fraction, mpf, ...).',
        "",
        "    ``exact`` converts an (numerator, denominator) pair; without it the float COEFF are used.",
        '    """',
        "    scales = (one, E / h, E / h**2, K / h, K / h**2)",
        "    if exact is None:",
        "        return COEFF * np.array([scales[s] for s in SCALE_OF], dtype=float)",
        "    return [exact(p, q) * scales[s] for (p, q), s in zip(EXACT, SCALE_OF)]",
        "",
        "",
        "def banded(n1, nd, n2, V, ab):",
        '    """Fill ``ab`` (shape (LOWER + UPPER + 1, size), zeros) with ab[UPPER + i - j, j] = A[i, j]."""',
        "    n = n1 + nd + n2",
    ]
    for b in spec.blocks:
        out.append(f"    # {b.title} (eq. {b.equation}), nodes {b.nodes}: {b.formula}")
        sides = {c.index: c.side for c in b.clips}
        for c in b.clips:
            out.append(f"    c{c.index} = min(max(0, {linear_code(c.reach)}), {linear_code(c.count)})")
        for s in b.slices:
            col, cnt = linear_code(s.col), linear_code(s.count)
            lo, hi = col, f"{col} + {cnt}"
            if s.clip is not None:
                lo, hi = (f"{lo} + c{s.clip}", hi) if sides[s.clip] == "first" else (lo, f"{hi} - c{s.clip}")
            diag = f"UPPER + {s.diag}" if s.diag >= 0 else f"UPPER - {-s.diag}"
            out.append(f"    ab[{diag}, {lo}:{hi}] = V[{s.coef}]")
        for c in b.clips:
            col, cnt, reach = linear_code(c.col), linear_code(c.count), linear_code(c.reach)
            if c.side == "first":
                out += [f"    for t in range(c{c.index}):", f"        shift = {reach} - t"]
            else:
                out += [f"    for t in range({cnt} - c{c.index}, {cnt}):",
                        f"        shift = -({reach} - ({cnt} - 1 - t))"]
            out += [f"        for o, i in CLIP{c.index}[shift]:",
                    f"            ab[UPPER {'+' if c.diag >= 0 else '-'} {abs(c.diag)} - o, {col} + t + o] = V[i]"]
        if b.family:
            f = b.family
            m = lay.m
            out += [
                f"    k = np.arange({linear_code(f.first)}, {linear_code(f.first)} + {linear_code(f.count)})",
                f"    q = np.minimum(np.minimum(k - n1, M), n1 + nd - k)",
                f"    col = k - ({linear_code(f.first)}) + {linear_code(f.col)}",
                "    Vo = np.asarray(V, dtype=object) if not isinstance(V, np.ndarray) else V",
                "    # rows with the full horizon q = M are one contiguous run: plain diagonal slices;",
                "    # only the (at most 2M - 2) rows with q < M near a and b go through the gather",
                "    bulk = np.flatnonzero(q == M)",
                "    b0, b1 = (int(bulk[0]), int(bulk[-1]) + 1) if bulk.size else (0, 0)",
                "    edge = np.flatnonzero(q < M)",
                f"    for o in range(-M, M + 1):",
                f"        d = UPPER + {linear_code(_add(f.row, _neg(f.col)))} - o",
                f"        if b1 > b0:",
                f"            ab[d, int(col[b0]) + o:int(col[b0]) + o + b1 - b0] = Vo[FAMILY[M, o + M]]",
                f"        sel = edge[q[edge] >= abs(o)]",
                f"        ab[d, col[sel] + o] = Vo[FAMILY[q[sel], o + M]]",
            ]
    out += ["    return ab", "", "",
            "def rhs(n1, nd, n2, fb, g, u0, ul, out):",
            '    """Fill ``out`` (zeros, length size) with the load vector; ``fb`` holds f_b at nodes 0..n."""',
            "    n = n1 + nd + n2"]
    for r in spec.rhs:
        row = linear_code(r.row)
        if r.kind == "fb":
            cnt, first = linear_code(r.count), linear_code(r.first)
            out.append(f"    out[{row}:{row} + {cnt}] = fb[{first}:{first} + {cnt}]")
        else:
            out.append(f"    out[{row}] = {r.kind}")
    out += ["    return out", "", "",
            "def to_grid(n1, nd, n2, U):",
            '    """Displacement on the grid nodes 0..n: FD copies on [0, a) and (b, ℓ], PD copy on [a, b]."""',
            "    n = n1 + nd + n2"]
    pieces = []
    for name, start, first, size in spec.copy_starts:
        lo = {"G": (0, 0, 0, 0), "L": (0, 0, 0, 0), "P": (1, 0, 0, 0), "R": (1, 1, 0, 1)}[name]
        hi = {"G": (1, 1, 1, 0), "L": (1, 0, 0, -1), "P": (1, 1, 0, 0), "R": (1, 1, 1, 0)}[name]
        a = _add(start, lo, _neg(first))
        b = _add(start, hi, _neg(first), (0, 0, 0, 1))
        pieces.append(f"U[{linear_code(a)}:{linear_code(b)}]")
    out.append(f"    return np.concatenate(({', '.join(pieces)},))" if len(pieces) > 1 else f"    return {pieces[0]}")
    out.append("")
    return "\n".join(out)


def generate(method: str, bc: str, m: int, variant: str = "text") -> str:
    return render(describe(build_layout(method, bc, m, variant)))


def shipped_layouts():
    """The kernels committed under numeric/_generated: FDM, and every method and variant for m = 1..8."""
    for bc in BCS:
        yield build_layout("FDM", bc, 1)
        for method in METHODS[1:]:
            for variant in (("text", "published") if method == "MSCM" else ("text",)):
                for m in SHIPPED_M:
                    yield build_layout(method, bc, m, variant)


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _without_version(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if "sympy" not in line or "Generated by" not in line)


def write_shipped(directory: Path = SHIPPED_DIR) -> list[Path]:
    written = []
    for layout in shipped_layouts():
        path = directory / f"{layout.key}.py"
        text = render(describe(layout))
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            _atomic_write(path, text)
            written.append(path)
    init = directory / "__init__.py"
    if not init.exists():
        _atomic_write(init, '"""Committed generated assembly modules (see symbolic.codegen). Do not edit."""\n')
    return written


def check_shipped(directory: Path = SHIPPED_DIR) -> list[str]:
    """Names of committed modules that are missing, stale or unexpected (the sympy version line aside)."""
    problems, expected = [], set()
    for layout in shipped_layouts():
        path = directory / f"{layout.key}.py"
        expected.add(path.name)
        if not path.exists():
            problems.append(f"missing {path.name}")
        elif _without_version(path.read_text(encoding="utf-8")) != _without_version(render(describe(layout))):
            problems.append(f"stale {path.name}")
    for path in directory.glob("*.py"):
        if path.name != "__init__.py" and path.name not in expected:
            problems.append(f"unexpected {path.name}")
    return problems


def cache_dir() -> Path:
    root = os.environ.get("PDCOUPLE_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "pdcouple")
    return Path(root) / "generated"


def ensure_cached(method: str, bc: str, m: int, variant: str = "text") -> Path:
    """Path of the module for these inputs: the shipped one, or one generated into the cache."""
    layout = build_layout(method, bc, m, variant)
    shipped = SHIPPED_DIR / f"{layout.key}.py"
    if shipped.exists():
        return shipped
    sig = signature(layout)
    path = cache_dir() / f"{layout.key}_{sig[:16]}.py"
    if not path.exists():
        _atomic_write(path, render(describe(layout)))
    return path
