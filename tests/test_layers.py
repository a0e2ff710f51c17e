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
        import numeric
        from numeric import assemble, solve, shipped_kernel
        from numeric.delta import delta, signed_max
        h = 1 / 16
        n1, nd, n2 = 16, 16, 16
        x = np.arange(n1 + nd + n2 + 1) * h
        fb = lambda t: -12 * t**2
        u = {}
        for method in ("FDM", "MSCM", "VHCM", "MDCM"):
            kernel = shipped_kernel(method, "mixed", 2, "text")
            system = assemble(kernel, n1, nd, n2, h, 1.0, fb(x), 4 * 27.0, 0.0, 0.0)
            u[method] = system.to_grid(solve(system))
        d = signed_max(delta(u["MSCM"], u["FDM"]))
        assert 0.02 < d[0] < 0.03, d
        assert "sympy" not in sys.modules, "numeric imported sympy"
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def _coefficients() -> set[Fraction]:
    values = set()
    for path in (ROOT / "numeric" / "_generated").glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in tree.body:
            if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "EXACT":
                values |= {Fraction(p, q) for p, q in ast.literal_eval(node.value)}
    return {v for v in values if v not in (0, 1, -1, 2, -2)}


def test_no_stencil_coefficient_literal_in_numeric():
    coefficients = _coefficients()
    assert Fraction(11, 6) in coefficients and Fraction(-3, 2) in coefficients
    offenders = []
    for path in (ROOT / "numeric").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                    and not isinstance(node.value, bool):
                if Fraction(node.value) in coefficients or -Fraction(node.value) in coefficients:
                    offenders.append(f"{path.name}:{node.lineno}: {node.value}")
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) \
                    and all(isinstance(s, ast.Constant) and isinstance(s.value, int) for s in (node.left, node.right)):
                offenders.append(f"{path.name}:{node.lineno}: {node.left.value}/{node.right.value}")
    assert offenders == []


def test_symbolic_never_imports_numeric():
    for path in (ROOT / "symbolic").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                assert not any(n.split(".")[0] in ("numeric", "pdcouple") for n in names), path.name
