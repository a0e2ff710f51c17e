"""Layer rules: numeric never imports sympy on its float path and holds no stencil coefficient."""
from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_float_path_does_not_import_sympy():
    code = textwrap.dedent("""
        import sys
        import numpy as np
        import pdcouple.numeric
        assert "sympy" not in sys.modules, "importing pdcouple.numeric imported sympy"
        from pdcouple.numeric.assemble import assemble
        from pdcouple.numeric.delta import delta, signed_max, stable_delta
        from pdcouple.numeric.kernels import shipped_kernel
        from pdcouple.numeric.refine import refined_solve
        from pdcouple.numeric.residual import dd_rhs
        from pdcouple.numeric.solve import solve
        h = 1 / 16
        n1, nd, n2 = 16, 16, 16
        x = np.arange(n1 + nd + n2 + 1) * h
        fb = lambda t: -12 * t**2
        u, refined = {}, {}
        for method in ("FDM", "MSCM", "VHCM", "MDCM"):
            kernel = shipped_kernel(method, "mixed", 2, "text")
            system = assemble(kernel, (n1, nd, n2), h, 1.0, fb(x), 4 * 27.0, 0.0, 0.0)
            u[method] = system.to_grid(solve(system))
            b = dd_rhs(kernel, (n1, nd, n2), fb(x), 4 * 27.0, 0.0, 0.0)
            refined[method] = refined_solve(kernel, (n1, nd, n2), h, 1, 1, system.ab, b)
        d = signed_max(delta(u["MSCM"], u["FDM"]))
        assert 0.02 < d[0] < 0.03, d
        assert all(r.converged for r in refined.values())
        assert "sympy" not in sys.modules, "numeric imported sympy"
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_package_does_not_shadow_its_modules():
    """``import pdcouple.numeric.solve as s`` binds the module: the package exports nothing under
    the name of one of its modules."""
    import importlib
    import types

    import pdcouple.numeric
    import pdcouple.numeric.solve as s

    assert isinstance(s, types.ModuleType) and callable(s.solve)
    modules = {p.stem for p in (ROOT / "numeric").glob("*.py") if p.stem != "__init__"}
    assert set(pdcouple.numeric.__all__) == modules
    for name in modules:
        imported = importlib.import_module(f"pdcouple.numeric.{name}")
        assert getattr(pdcouple.numeric, name) is imported, name


def _coefficients() -> set[Fraction]:
    """Distinctive coefficient values of the committed generated modules.

    Integers and the simple binary fractions ±1/2, ±1/4, ±1/8 are left out: such literals are
    common in numerical code for other reasons (ratios, tolerances); 11/6, 1/3, 5/4, ... are not.
    """
    values = set()
    for path in (ROOT / "numeric" / "_generated").glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in tree.body:
            if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "EXACT":
                values |= {Fraction(p, q) for p, q in ast.literal_eval(node.value)}
    return {v for v in values if v.denominator != 1 and not (abs(v.numerator) == 1 and v.denominator in (2, 4, 8))}


def _stencil_rows() -> list[tuple[Fraction, ...]]:
    from pdcouple.symbolic.stencils import central_second, one_sided_first, pd_trapezoid
    stencils = [central_second(), one_sided_first("forward"), one_sided_first("backward")]
    stencils += [pd_trapezoid(q) for q in range(2, 9)]
    return [tuple(Fraction(int(w.p), int(w.q)) for w in s.weights) for s in stencils]


def _proportional(values, row) -> bool:
    if len(values) != len(row) or values[0] == 0:
        return False
    ratio = values[0] / row[0] if row[0] else None
    return ratio is not None and all(v == ratio * w for v, w in zip(values, row))


def test_no_stencil_coefficient_literal_in_numeric():
    """No float literal equal to a coefficient, no p/q literal, no literal weight sequence."""
    coefficients = _coefficients()
    rows = _stencil_rows()
    assert Fraction(11, 6) in coefficients and Fraction(-3, 2) in coefficients
    offenders = []
    for path in (ROOT / "numeric").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            where = f"{path.name}:{getattr(node, 'lineno', '?')}"
            if isinstance(node, ast.Constant) and isinstance(node.value, float):
                if Fraction(node.value) in coefficients or -Fraction(node.value) in coefficients:
                    offenders.append(f"{where}: {node.value}")
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) \
                    and all(isinstance(s, ast.Constant) and isinstance(s.value, int) for s in (node.left, node.right)):
                offenders.append(f"{where}: {node.left.value}/{node.right.value}")
            if isinstance(node, (ast.Tuple, ast.List)) and len(node.elts) >= 3:
                try:
                    values = [Fraction(ast.literal_eval(e)) for e in node.elts]
                except (ValueError, TypeError, SyntaxError):
                    continue
                if any(_proportional(values, r) or _proportional(values[::-1], r) for r in rows):
                    offenders.append(f"{where}: {values}")
    assert offenders == []


def test_symbolic_never_imports_numeric():
    for path in (ROOT / "symbolic").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                assert not any(n.split(".")[0] == "pdcouple" and n.split(".")[1:2] != ["symbolic"] for n in names), path.name
