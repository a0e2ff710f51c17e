"""The paper's configurations (section 6) as Case factories, shared by the tests."""
from __future__ import annotations

from fractions import Fraction

from pdcouple.cases import Case

PAPER = dict(length=Fraction(3), a=Fraction(1), b=Fraction(2))
QUARTIC = {"mixed": "x**4", "dirichlet": "16/81*x**2*(3-x)**2"}


def paper_case(method: str, bc: str, delta: Fraction, m: int, variant: str = "text", **kw) -> Case:
    params = dict(PAPER)
    params.update({k: kw.pop(k) for k in ("length", "a", "b") if k in kw})
    return Case(method, bc, params["length"], params["a"], params["b"], Fraction(delta), m,
                kw.pop("solution", QUARTIC[bc]), variant=variant, **kw)


