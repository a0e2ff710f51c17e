"""Patches as short as a budget on the predicted error allows, within the layout's size rules.

A placement is a tuple of patches (k_a, k_b) in grid indices. :class:`Rules` reads from the method's
layout (``symbolic.sizes.size_rules``) the least distance of a patch from each end, the least patch
length and the least gap between two patches (2δ + h and more, extensions §3), in grid spacings.

:func:`place` searches the one-parameter family of the super-level sets {|η|/E > t} of the
indicator's sources (``pdcouple.adapt.indicator``): each set is closed up to the rules (intervals too close
merged, too short grown, kept off the ends) and the largest t whose placement meets the budget is
found by bisection in log t; then each end is moved inwards, one at a time, as long as the budget
still holds. The predicted error is the a priori estimate of ``pdcouple.adapt.estimate``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .estimate import predicted

BISECTIONS = 40
MAX_PATCHES = 16          # more patches than this are merged across their narrowest gaps


@dataclass(frozen=True)
class Rules:
    """Least sizes in grid spacings: from the left end, patch length, gap, to the right end (the
    layout's size rules and the patch rules of ``pdcouple.model``)."""

    left: int
    length: int
    gap: int
    right: int

    @classmethod
    def of(cls, method: str, bc: str, m: int, variant: str) -> "Rules":
        from pdcouple.symbolic.layouts import build_layout
        from pdcouple.symbolic.sizes import size_rules
        least = [1] * 5
        for rule in size_rules(build_layout(method, bc, m, variant, 2)):
            used = [i for i, c in enumerate(rule.coeffs) if c]
            if len(used) == 1:
                i = used[0]
                least[i] = max(least[i], -(-rule.bound // rule.coeffs[i]))
        # and the rules of pdcouple.model for every method: the overlaps lie in the bar (a ≥ δ,
        # b ≤ ℓ − δ) and two patches are at least 2δ + h apart
        return cls(left=max(least[0], m), length=max(least[1], least[3]), gap=max(least[2], 2 * m + 1),
                   right=max(least[4], m))


def close(intervals, rules: Rules, n: int):
    """The intervals (sorted, in grid indices) made a valid placement, or None if none exists."""
    out = []
    lo_end, hi_end = rules.left, n - rules.right
    if hi_end - lo_end < rules.length:
        return None
    for a, b in intervals:
        a, b = max(a, lo_end), min(b, hi_end)
        if b - a < rules.length:
            mid = (a + b) // 2
            a = max(lo_end, min(mid - rules.length // 2, hi_end - rules.length))
            b = a + rules.length
        if out and a - out[-1][1] < rules.gap:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    while len(out) > MAX_PATCHES:
        i = min(range(len(out) - 1), key=lambda j: out[j + 1][0] - out[j][1])
        out[i:i + 2] = [(out[i][0], out[i + 1][1])]
    return tuple(out)


def density(indicator) -> np.ndarray:
    """|source| / (E Δx) on each sample interval: how much error a unit length left local makes."""
    E = (indicator.E[1:] + indicator.E[:-1]) / 2
    return np.abs(indicator.source) / (E * np.diff(indicator.x))


def level_set(indicator, t: float, rules: Rules):
    """The valid placement covering the sample intervals of density > t, ends rounded outwards."""
    above = density(indicator) > t
    if not above.any():
        return ()
    edges = np.flatnonzero(np.diff(np.concatenate(([0], above.view(np.int8), [0]))))
    k = indicator.k
    intervals = [(int(k[s]), int(k[e])) for s, e in zip(edges[::2].tolist(), edges[1::2].tolist())]
    return close(intervals, rules, indicator.n)


def tighten(placement, passes, rules: Rules, go_on=lambda: True):
    """Move each end inwards, by bisection on grid indices, while ``passes(trial)`` holds (and
    ``go_on()``, a budget of trials): the predicted error on the way to a placement, the a
    posteriori estimate (a solve each) at the end of the loop."""
    placement = list(placement)
    for i in range(len(placement)):
        for side in (0, 1):
            a, b = placement[i]
            good, bad = (a, b - rules.length + 1) if side == 0 else (b, a + rules.length - 1)
            while abs(bad - good) > 1 and go_on():
                mid = (good + bad) // 2
                trial = list(placement)
                trial[i] = (mid, b) if side == 0 else (a, mid)
                if passes(tuple(trial)):
                    good = mid
                else:
                    bad = mid
            placement[i] = (good, b) if side == 0 else (a, good)
    return tuple(placement)


def widest(rules: Rules, n: int):
    """The longest placement the rules allow: one patch from the least distance of the left end to
    that of the right end (None when the bar is too short for any)."""
    return close([(rules.left, n - rules.right)], rules, n)


def place(indicator, budget: float, rules: Rules):
    """(placement, predicted error): the shortest placement of the family meeting ``budget``, or
    (widest valid placement, its predicted error) when none does (then the error exceeds the budget)."""
    if predicted(indicator, ()) <= budget:
        return (), predicted(indicator, ())
    rho = density(indicator)
    positive = rho[rho > 0]
    longest = widest(rules, indicator.n)
    if longest is None or positive.size == 0:
        return longest or (), predicted(indicator, longest or ())
    if predicted(indicator, longest) > budget:
        return longest, predicted(indicator, longest)
    lo, hi = np.log(positive.min()) - 1.0, np.log(positive.max())
    best = longest
    for _ in range(BISECTIONS):
        mid = (lo + hi) / 2
        trial = level_set(indicator, float(np.exp(mid)), rules)
        if trial is not None and trial and predicted(indicator, trial) <= budget:
            best, lo = trial, mid
        else:
            hi = mid
        if hi - lo < 1e-3:
            break
    best = tighten(best, lambda trial: predicted(indicator, trial) <= budget, rules)
    return best, predicted(indicator, best)


def between(short, long, t: float, rules: Rules, n: int):
    """A placement a fraction t of the way from ``short`` to ``long``: each patch of ``short`` grown
    towards the ends of the patch of ``long`` that holds it, but not past the middle of the gap to
    a neighbour in ``short`` (two patches that ``long`` covers with one stay two unless the rules
    merge them), closed up to the rules."""
    grown = []
    for i, (a, b) in enumerate(short):
        A, B = next(((A, B) for A, B in long if A <= a and b <= B), (a, b))
        if i > 0:
            A = max(A, (short[i - 1][1] + a) // 2)
        if i + 1 < len(short):
            B = min(B, -(-(b + short[i + 1][0]) // 2))
        grown.append((math.floor(a - t * (a - A)), math.ceil(b + t * (B - b))))    # outwards: t > 0 moves both
    return close(sorted(grown), rules, n)


def length(placement) -> int:
    """Total length in grid spacings."""
    return sum(b - a for a, b in placement)
