"""The name of a generated kernel module: one rule for the generator (``symbolic.codegen``, through
``Layout.key``) and the loader (``numeric.kernels``). Plain Python, so ``numeric`` can import it
without sympy."""
from __future__ import annotations


def kernel_name(method: str, bc: str, m: int, variant: str = "text") -> str:
    """e.g. ``mscm_published_mixed_m8``, ``vhcm_dirichlet_m2``, ``fdm_mixed``: the variant only for
    MSCM, m for every coupled method."""
    var = f"_{variant}" if method == "MSCM" else ""
    suffix = f"_m{m}" if method != "FDM" else ""
    return f"{method.lower()}{var}_{bc}{suffix}"
