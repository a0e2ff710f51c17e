"""The name of a generated kernel module: one rule for the generator (``symbolic.codegen``, through
``Layout.key``) and the loader (``numeric.kernels``), and its inverse. Plain Python, so ``numeric``
can import it without sympy."""
from __future__ import annotations

import re

from .vocabulary import BCS, METHODS, VARIANTS

_NAME = re.compile(rf"^({'|'.join(m.lower() for m in METHODS)})(?:_({'|'.join(VARIANTS)}))?_({'|'.join(BCS)})"
                   r"(?:_m([1-9][0-9]*))?(?:_p([2-9]|[1-9][0-9]+))?(?:_[0-9a-f]{16})?$")


def kernel_name(method: str, bc: str, m: int, variant: str = "text", patches: int = 1) -> str:
    """e.g. ``mscm_published_mixed_m8``, ``vhcm_dirichlet_m2``, ``fdm_mixed``, ``mdcm_mixed_m4_p2``: the
    variant only for MSCM, m for every coupled method, the number of patches when it is not one."""
    var = f"_{variant}" if method == "MSCM" else ""
    suffix = f"_m{m}" if method != "FDM" else ""
    several = f"_p{patches}" if patches != 1 else ""
    return f"{method.lower()}{var}_{bc}{suffix}{several}"


def cache_name(method: str, bc: str, m: int, variant: str, signature: str, patches: int = 1) -> str:
    """File name of a cached module: the kernel name and the first 16 hex digits of its signature."""
    return f"{kernel_name(method, bc, m, variant, patches)}_{signature[:16]}.py"


def parse_kernel_name(stem: str) -> tuple[str, str, int, str] | None:
    """(method, bc, m, variant) of a module name (or cache file stem), or None if it is not one.

    The inverse of :func:`kernel_name`: ``parse_kernel_name(kernel_name(*k)) == k`` for canonical k;
    a name of several patches gives (method, bc, m, variant, patches).
    """
    match = _NAME.match(stem)
    if match is None:
        return None
    method, variant, bc, m, patches = match.groups()
    method = method.upper()
    if (method == "MSCM") != (variant is not None) or (method == "FDM") != (m is None):
        return None
    if patches is not None and (m is None or method == "PD"):
        return None
    inputs = (method, bc, int(m) if m else 1, variant or "text")
    return inputs + (int(patches),) if patches else inputs
