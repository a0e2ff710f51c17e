"""The ``[dynamics]`` section of a scene: the time-domain and frequency-domain problem as data.

Extensions §5: ρ ü = F − K u on the scene's bar, with K the static rows of each method and
(here) F = 0 and u = 0 at both ends (free waves; the time domain supports Dirichlet ends only).
Keys, all optional (docs/scenes.md):

* ``rho`` — the density ρ > 0, exact (default 1);
* ``t_end`` — the end of the run, exact > 0; omitted, the time the packet needs to cross the
  patch and leave it (:func:`default_t_end`), or one crossing of the bar ℓ √(ρ/E) for initial data
  given by expressions;
* ``cfl`` — the safety factor on the stable step 2/√λ_max of the reduced operator, in (0, 1]
  (default 9/10, :data:`pdcouple.dynamics.simulate.SAFETY`);
* the initial condition: ``packet = { theta0 = "pi/8", width = "2", center = "18" }``, a right-going
  Gaussian packet of central wavenumber θ₀ = k h ∈ (0, π) whose envelope has standard deviation
  ``width`` in x (spectral width σ = h/width, :mod:`pdcouple.dynamics.packets`) centred at
  ``center`` (default: as close to the patch as it fits); or ``displacement`` = u(x, 0) and
  ``velocity`` = u̇(x, 0) (default "0"), expressions in x parsed safely;
* ``theta`` — the wavenumbers of the ``reflection`` output (default: the packet's θ₀);
* ``unstable`` — ``"refuse"`` (default) or ``"warn"``: what to do with a method whose reduced
  operator has eigenvalues off the non-negative real axis (as ``simulate.prepare(unstable=...)``).

:func:`parse_section` checks every key at load time and raises through the scene's checker, so a
bad value reads ``FILE: [dynamics] key = value RULE``; :func:`check_scene` applies the rules that
involve the rest of the scene (Dirichlet ends, the packet fitting left of the patch for every δ and
m, the bar long enough that nothing returns from its ends into the measured regions, the unknown
and work limits). Main entry points: :class:`Dynamics`, :func:`parse_section`, :func:`check_scene`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str
from pdcouple.vocabulary import DYNAMICS_OUTPUTS as OUTPUTS

TIME_OUTPUTS = ("energy", "spacetime")
KEYS = ("rho", "t_end", "cfl", "packet", "displacement", "velocity", "theta", "unstable")
PACKET_KEYS = ("theta0", "width", "center")
TAILS = Fraction(17, 2)        # packets.TAILS: the envelope is e^{−36} at center ± TAILS · width
GAP = 3                         # FD spacings between a measured region and an overlap (packets.experiment)
MAX_WORK = 10 ** 10             # time steps × unknowns of one simulation


@dataclass(frozen=True)
class Packet:
    theta0: str
    theta0_value: float
    width: Fraction
    center: Fraction | None


@dataclass(frozen=True)
class Dynamics:
    rho: Fraction = Fraction(1)
    t_end: Fraction | None = None
    cfl: Fraction = Fraction(9, 10)
    packet: Packet | None = None
    displacement: str | None = None
    velocity: str = "0"
    thetas: tuple = ()             # ((text, float), ...)
    unstable: str = "refuse"

    def center(self, scene) -> Fraction:
        """The packet's centre: given, or TAILS widths left of the closest measured region."""
        if self.packet.center is not None:
            return self.packet.center
        return left_edge(scene) - TAILS * self.packet.width

    def end_time(self, scene, delta: Fraction, m: int) -> float:
        if self.t_end is not None:
            return float(self.t_end)
        if self.packet is None:
            return float(scene.length) * math.sqrt(float(self.rho / scene.E))
        return default_t_end(self, scene, delta, m)


def measured(scene, delta: Fraction, m: int) -> tuple[int, int]:
    """Grid nodes (left_end, right_start): the FD regions [0, left_end] and [right_start, n] where the
    reflected and transmitted energies are measured, GAP spacings clear of the overlaps."""
    h = delta / m
    return int(scene.a / h) - m - GAP, int(scene.b / h) + m + GAP


def left_edge(scene) -> Fraction:
    """x of the leftmost left_end over the scene's (δ, m)."""
    return min(scene.a - d - GAP * d / m for d in scene.deltas for m in scene.ms)


def speed(dyn: Dynamics, scene) -> float:
    return math.sqrt(float(scene.E / dyn.rho))


def default_t_end(dyn: Dynamics, scene, delta: Fraction, m: int) -> float:
    """The packet's trailing edge (centre − TAILS widths) leaves the patch: it reaches the right
    measured region, and what the far interface reflects reaches the left one, at the slowest
    group velocity of the band, c cos(θ_hi/2) (central differences are no slower, module packets)."""
    h = float(delta / m)
    left_end, right_start = measured(scene, delta, m)
    tail = float(dyn.center(scene) - TAILS * dyn.packet.width)
    far = float(scene.b + delta)
    hi = dyn.packet.theta0_value + float(TAILS) * h / float(dyn.packet.width)
    slowest = speed(dyn, scene) * math.cos(hi / 2)
    return max(right_start * h - tail, (far - tail) + (far - left_end * h)) / slowest


def parse_section(check, raw: dict) -> Dynamics:
    """The section's values, each checked on its own (module docstring)."""
    if not raw:
        return Dynamics()
    fail = lambda key, value, rule: check.fail("dynamics", key, value, rule)
    rho = check.rational("dynamics", "rho", raw.get("rho", "1"))
    if rho <= 0:
        fail("rho", raw.get("rho"), "must be positive (the density ρ)")
    cfl = check.rational("dynamics", "cfl", raw.get("cfl", "9/10"))
    if not 0 < cfl <= 1:
        fail("cfl", raw.get("cfl"), "must lie in (0, 1]: it multiplies the stable step 2/√λ_max")
    t_end = None
    if "t_end" in raw:
        t_end = check.rational("dynamics", "t_end", raw["t_end"])
        if t_end <= 0:
            fail("t_end", raw["t_end"], "must be positive (omit it for the time the packet needs to leave the patch)")
    unstable = check.choice("dynamics", "unstable", raw.get("unstable", "refuse"), ("refuse", "warn"))
    packet = _packet(check, raw["packet"]) if "packet" in raw else None
    if packet is not None and ("displacement" in raw or "velocity" in raw):
        fail("packet", raw["packet"], "cannot be combined with displacement/velocity: give one initial condition")
    if "velocity" in raw and "displacement" not in raw:
        fail("velocity", raw["velocity"], "needs displacement = u(x, 0) too")
    texts = {}
    for key in ("displacement", "velocity"):
        if key in raw:
            texts[key] = _expression(check, key, raw[key])
    thetas = tuple(check.listed("dynamics", "theta", raw["theta"], lambda s, k, v: _theta(check, k, v))) \
        if "theta" in raw else ((packet.theta0, packet.theta0_value),) if packet else ()
    return Dynamics(rho=rho, t_end=t_end, cfl=cfl, packet=packet, displacement=texts.get("displacement"),
                    velocity=texts.get("velocity", "0"), thetas=thetas, unstable=unstable)


def _theta(check, key, value) -> tuple[str, float]:
    from .cli import parse_theta
    if not isinstance(value, str):
        check.fail("dynamics", key, value, "must be an expression string such as \"pi/8\"")
    try:
        return value, parse_theta(value)[1]
    except InputError as exc:
        check.fail("dynamics", key, value, exc.rule)


def _expression(check, key, value) -> str:
    from pdcouple.symbolic.expressions import parse_expression
    try:
        parse_expression(value, key, symbols=("x",))
    except InputError as exc:
        check.fail("dynamics", key, value, exc.rule)
    return value


def _packet(check, value) -> Packet:
    if not isinstance(value, dict):
        check.fail("dynamics", "packet", value, "must be a table such as { theta0 = \"pi/8\", width = \"2\" }")
    for key in value:
        if key not in PACKET_KEYS:
            check.fail("dynamics", f"packet.{key}", value[key], f"is not a packet key; keys: {', '.join(PACKET_KEYS)}")
    for key in ("theta0", "width"):
        if key not in value:
            check.fail("dynamics", f"packet.{key}", None, "is required in packet")
    text, theta0 = _theta(check, "packet.theta0", value["theta0"])
    width = check.rational("dynamics", "packet.width", value["width"])
    if width <= 0:
        check.fail("dynamics", "packet.width", value["width"], "must be positive (the envelope's standard deviation)")
    center = check.rational("dynamics", "packet.center", value["center"]) if "center" in value else None
    return Packet(text, theta0, width, center)


def check_scene(check, scene, dyn: Dynamics) -> None:
    """Rules that involve the bar, the patch, the methods and the outputs (module docstring)."""
    wanted = [o for o in scene.outputs if o in OUTPUTS]
    if not wanted:
        return
    raw = scene.raw.get("dynamics", {})
    if "reflection" in wanted:
        if not dyn.thetas:
            check.fail("dynamics", "theta", None, "is required for the output reflection (or give a packet)")
        if scene.options.arithmetic == "exact":
            check.fail("methods", "arithmetic", "exact", "cannot be used with reflection: e^{iθk} is not rational "
                                                         "(use float64 or mpmath:DIGITS)")
    if not any(o in TIME_OUTPUTS for o in wanted):
        return
    if scene.options.arithmetic != "float64":
        check.fail("methods", "arithmetic", scene.options.name, "cannot be used with energy or spacetime: the time "
                                                                "domain is integrated in float64")
    for p in scene.problems:
        if p.bc != "dirichlet":
            check.fail("boundary", "right", scene.raw.get("boundary", {}).get("right"),
                       "must be dirichlet for energy and spacetime: the time domain supports Dirichlet ends only")
    if dyn.packet is None and dyn.displacement is None:
        check.fail("dynamics", "packet", None, "or displacement is required for energy and spacetime")
    for delta in scene.deltas:
        for m in scene.ms:
            if dyn.packet is not None:
                _check_packet(check, scene, dyn, raw.get("packet", {}), delta, m)
            _check_size(check, scene, dyn, raw, delta, m)


def _check_packet(check, scene, dyn: Dynamics, raw: dict, delta: Fraction, m: int) -> None:
    h, p = delta / m, dyn.packet
    where = f"(with δ = {fraction_str(delta)}, m = {m})"
    sigma = float(h / p.width)
    lo, hi = p.theta0_value - float(TAILS) * sigma, p.theta0_value + float(TAILS) * sigma
    if not (0 < lo and hi < math.pi):
        check.fail("dynamics", "packet.width", raw.get("width"),
                   f"{where}: the packet's band θ₀ ± 8.5 h/width = [{lo:.4g}, {hi:.4g}] must lie in (0, π): use a "
                   "wider packet or move θ₀")
    left_end, right_start = measured(scene, delta, m)
    center = dyn.center(scene)
    if center - TAILS * p.width < 0 or center + TAILS * p.width > left_end * h:
        key = "packet.center" if p.center is not None else "packet.width"
        check.fail("dynamics", key, raw.get("center" if p.center is not None else "width"),
                   f"{where}: the packet, centre ± 8.5 widths = [{float(center - TAILS * p.width):.6g}, "
                   f"{float(center + TAILS * p.width):.6g}], must lie in [0, {float(left_end * h):.6g}], the finite-"
                   "difference region left of the patch")
    if dyn.t_end is not None:
        return
    t_end, c = default_t_end(dyn, scene, delta, m), speed(dyn, scene)
    front = float(center + TAILS * p.width)
    back_right = 2 * float(scene.length) - front - right_start * float(h)
    back_left = 2 * float(scene.a - delta) - front + left_end * float(h)
    if c * t_end > back_right:
        need = (c * t_end + front + right_start * float(h)) / 2
        check.fail("bar", "length", scene.raw.get("bar", {}).get("length"),
                   f"{where} is too short for the packet: what reaches x = ℓ would return into the measured region "
                   f"before t_end = {t_end:.6g}; use ℓ ≥ {need:.6g}")
    if c * t_end > back_left:
        check.fail("dynamics", "packet.width", raw.get("width"),
                   f"{where}: what the patch reflects would return from x = 0 into the measured region before "
                   f"t_end = {t_end:.6g}; use a narrower packet or move the patch right")


def _check_size(check, scene, dyn: Dynamics, raw: dict, delta: Fraction, m: int) -> None:
    from pdcouple.limits import check_unknowns
    n = int(scene.length * m / delta)
    try:
        check_unknowns(n + 1 + 4 * m + 8, "float64", argument="delta", what="the simulation:")
    except InputError as exc:
        check.fail("nonlocal", "delta", fraction_str(delta), f"(m = {m}): {exc.rule}")
    t_end = dyn.end_time(scene, delta, m)
    steps = t_end / (float(dyn.cfl) * float(delta / m) * math.sqrt(float(dyn.rho / scene.E)))
    if steps * (n + 1) > MAX_WORK:
        check.fail("dynamics", "t_end", raw.get("t_end", f"{t_end:.6g} (default)"),
                   f"(with δ = {fraction_str(delta)}, m = {m}): about {steps:.3g} steps of {n + 1} unknowns exceed "
                   f"{MAX_WORK:.0e} unknown-steps; use a shorter t_end or a coarser grid")
