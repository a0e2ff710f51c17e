"""Product kinds of the scene outputs ``energy``, ``reflection`` and ``spacetime`` (docs/dynamics.md).

==================  ==============================  ==============================================
kind                parameters                      needs
==================  ==============================  ==============================================
dynamics_model      method, variant, delta, m       –  (static rows, reduced, spectrum checked)
simulation          method, variant, delta, m       dynamics_model
energy              method, variant, delta, m       simulation (and the frequency-domain ⟨R⟩, ⟨T⟩)
reflection          method, variant, delta, m,      –  (the frequency-domain window only)
                    theta
spacetime           method, variant, delta, m       simulation
==================  ==============================  ==============================================

The bar, patch, δ, m and methods are the scene's (one Dirichlet problem); ρ, the step's safety
factor, t_end and the initial data come from ``[dynamics]`` (:mod:`pdcouple.dynamics.section`).
A ``dynamics_model`` is :func:`pdcouple.dynamics.simulate.prepare` on the scene's grid; a method
whose reduced operator has eigenvalues off the non-negative real axis is refused with one line
naming ``[methods]`` (or run with a warning under ``unstable = "warn"``). A ``simulation`` runs
central differences to t_end and keeps the energy history, subsampled snapshots and the
reflected and transmitted FD energies (:func:`pdcouple.dynamics.simulate.local_energy`). An
``energy`` record adds the spectrally weighted ⟨R⟩, ⟨T⟩ (:func:`pdcouple.dynamics.packets.predicted`),
which the measured ratios must reproduce. A ``reflection`` record is exactly a line of
``pdcouple reflect --json`` (:func:`pdcouple.dynamics.cli.reflect_records`); the patch width is b − a.
A ``spacetime`` value is a :class:`SpaceTime`, drawn only when its files are written.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from pdcouple.products import Key, register
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str

from .section import measured

SNAPSHOTS, ENERGY_POINTS, COLUMNS = 400, 2000, 1500


def _refuse(ctx, section: str, key: str, value, rule: str) -> InputError:
    return InputError(Path(ctx.scene.path).name, f"[{section}] {key} = {value} {rule}")


def _sizes(ctx, method, delta, m):
    from pdcouple.model import geometry
    s = ctx.scene
    return geometry(s.problem("dirichlet", "0"), s.discretization(method, delta, m)).sizes


@register("dynamics_model", weight=lambda k, ctx: float(ctx.scene.length * k["m"] / k["delta"]) / 100)
def _dynamics_model(k, ctx, values):
    from .simulate import UnstableWarning, prepare
    s, dyn = ctx.scene, ctx.scene.dynamics
    method, variant, delta, m = k["method"], k["variant"], k["delta"], k["m"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableWarning)
        model = prepare(method, m, _sizes(ctx, method, delta, m), variant=variant, h=delta / m, E=s.E, rho=dyn.rho,
                        unstable="warn")
    spec = model.spectrum
    if not spec.real_nonnegative:
        why = (f"({method}{' ' + variant if variant else ''}, δ = {fraction_str(delta)}, m = {m}): the reduced operator "
               f"has eigenvalues off the non-negative real axis (max |Im λ| = {spec.max_imag:.3g}, min Re λ = "
               f"{spec.min_real:.3g}; {spec.how}), so central differences grow without bound")
        if dyn.unstable == "refuse":
            raw = s.raw.get("methods", {})
            section_key = ("variant", raw.get("variant", raw.get("mscm_variant", "text"))) if method == "MSCM" else \
                ("use", "[" + ", ".join(s.methods) + "]")
            raise _refuse(ctx, "methods", *section_key, why + "; choose another method or variant, or set "
                                                              "[dynamics] unstable = \"warn\" to watch the growth")
        warnings.warn(UnstableWarning(why), stacklevel=2)
    return model


@dataclass
class Simulation:
    """One run: the model, the step, the history and the energies measured at t_end."""

    model: object
    dt: float
    steps: int
    history: object
    x: np.ndarray                # the positions of the snapshot columns
    initial: float
    reflected: float
    transmitted: float
    residual: float
    sigma: float | None
    center: Fraction | None


def _initial(ctx, model, dt: float):
    s, dyn = ctx.scene, ctx.scene.dynamics
    if dyn.packet is not None:
        from .packets import packet
        h, c = model.h, math.sqrt(model.E / model.rho)
        sigma = h / float(dyn.packet.width)
        u0, u1 = packet(model.n, float(dyn.center(s)) / h, dyn.packet.theta0_value, sigma, dt * c / h)
        return model.from_grid(u0), model.from_grid(u1), sigma
    from .simulate import initial_from_expressions
    x0, x1 = initial_from_expressions(model, dyn.displacement, dyn.velocity, dt)
    for name, v in (("displacement", x0), ("velocity", x1)):
        bad = np.flatnonzero(~np.isfinite(v))
        if len(bad):
            text = dyn.displacement if name == "displacement" else dyn.velocity
            raise _refuse(ctx, "dynamics", name, text, f"is not finite at x = {model.own_nodes[bad[0]] * model.h:.6g}")
    return x0, x1, None


@register("simulation", needs=lambda k, ctx: [Key("dynamics_model", k.params)],
          weight=lambda k, ctx: float(ctx.scene.length * k["m"] / k["delta"]) / 10)
def _simulation(k, ctx, values):
    from .simulate import local_energy, run, stable_step
    s, dyn = ctx.scene, ctx.scene.dynamics
    model = values[ctx.needs(k)[0]]
    dt = stable_step(model, safety=float(dyn.cfl))
    x0, x1, sigma = _initial(ctx, model, dt)
    t_end = dyn.end_time(s, k["delta"], k["m"])
    steps = max(1, math.ceil(t_end / dt))
    stride = max(1, (model.n + 1) // COLUMNS)
    hist = run(model, x0, x1, dt, steps, energy_every=max(1, steps // ENERGY_POINTS),
               snapshot_every=max(1, steps // SNAPSHOTS), snapshot_nodes=slice(None, None, stride))
    x, x_new = hist.last
    g0, g1 = model.grid(x), model.grid(x_new)
    left_end, right_start = measured(s, k["delta"], k["m"])
    args = (dt, model.h, model.E, model.rho)
    peak = max(np.abs(model.grid(x0)).max(), 1e-300)
    return Simulation(model, float(dt), hist.steps, hist, np.arange(0, model.n + 1, stride) * model.h,
                      float(hist.energy[0]), float(local_energy(g1, g0, 0, left_end, *args)),
                      float(local_energy(g1, g0, right_start, model.n, *args)),
                      float(np.abs(g1[left_end:right_start + 1]).max() / peak), sigma,
                      dyn.center(s) if dyn.packet is not None else None)


@register("energy", needs=lambda k, ctx: [Key("simulation", k.params)])
def _energy(k, ctx, values):
    s, dyn = ctx.scene, ctx.scene.dynamics
    sim = values[ctx.needs(k)[0]]
    model, hist = sim.model, sim.history
    p = dyn.packet
    rec = {"bc": "dirichlet", "h": fraction_str(k["delta"] / k["m"]), "length": fraction_str(s.length),
           "a": fraction_str(s.a), "b": fraction_str(s.b), "E": fraction_str(s.E), "rho": fraction_str(dyn.rho),
           "cfl": fraction_str(dyn.cfl), "initial": "packet" if p else "expressions",
           "theta0": p.theta0 if p else None, "theta0_value": p.theta0_value if p else None,
           "width": fraction_str(p.width) if p else None,
           "center": fraction_str(sim.center) if p else None, "sigma": sim.sigma,
           "displacement": dyn.displacement, "velocity": dyn.velocity if not p else None,
           "t_end": sim.steps * sim.dt, "dt": sim.dt, "dt_max": float(model.spectrum.dt_max()),
           "steps": sim.steps, "spectrum": model.spectrum.record(), "stopped": hist.stopped or None}
    energy = np.asarray(hist.energy)
    rec |= {"times": [float(t) for t in hist.times], "energy": [float(e) for e in energy],
            "energy_excursion": float(np.abs(energy - energy[0]).max() / abs(energy[0])),
            "E_initial": sim.initial, "E_reflected": sim.reflected, "E_transmitted": sim.transmitted,
            "reflected_ratio": sim.reflected / sim.initial, "transmitted_ratio": sim.transmitted / sim.initial,
            "residual_amplitude": sim.residual}
    prediction = {"R_mean": None, "T_mean": None, "R_theta0": None, "T_theta0": None}
    if p is not None and k["method"] == "FDM":       # a homogeneous lattice: nothing is reflected
        prediction = {"R_mean": 0.0, "T_mean": 1.0, "R_theta0": 0.0, "T_theta0": 1.0}
    elif p is not None:
        from .packets import predicted
        c = math.sqrt(model.E / model.rho)
        full = predicted(k["method"], k["m"], model.sizes[1], p.theta0_value, sim.sigma, sim.dt * c / model.h,
                         k["variant"])
        prediction = {name: full[name] for name in prediction}
    return rec | prediction


REFLECT_FIELDS = {"width": ("nonlocal", "b"), "m": ("nonlocal", "m"), "theta": ("dynamics", "theta"),
                  "rho": ("dynamics", "rho"), "method": ("methods", "use"), "arithmetic": ("methods", "arithmetic")}


@register("reflection")
def _reflection(k, ctx, values):
    from .cli import reflect_records
    s = ctx.scene
    try:
        (record,) = reflect_records(k["method"], k["variant"] or "text", str(k["m"]), fraction_str(k["delta"]),
                                    fraction_str(s.b - s.a), k["theta"], fraction_str(s.E),
                                    fraction_str(s.dynamics.rho), s.options.name)
    except InputError as exc:
        section, name = REFLECT_FIELDS.get(exc.argument, ("nonlocal", "delta"))
        value = k["theta"] if name == "theta" else s.raw.get(section, {}).get(name)
        raise _refuse(ctx, section, name, value, f"(reflection of {k['method']}, m = {k['m']}): {exc.rule}") from None
    return record


def file_stem(k) -> str:
    """``spacetime_VHCM_delta1_4_m4`` (the variant after the method for MSCM)."""
    variant = f"_{k['variant']}" if k["variant"] else ""
    return f"spacetime_{k['method']}{variant}_delta{fraction_str(k['delta']).replace('/', '_')}_m{k['m']}"


class SpaceTime:
    """A space–time figure u(x, t) of one simulation: drawn only when written (:meth:`render`)."""

    def __init__(self, k, scene, simulation: Simulation):
        self.key, self.scene, self.simulation = k, scene, simulation
        self.stem = file_stem(k)

    def draw(self):
        from .spacetime import draw
        k, sim = self.key, self.simulation
        label = f"{k['method']}{' ' + k['variant'] if k['variant'] else ''}"
        return draw(np.asarray(sim.history.snapshots), sim.x, np.asarray(sim.history.snapshot_times), self.scene,
                    k["delta"], f"{label}, δ = {fraction_str(k['delta'])}, m = {k['m']}")

    def render(self) -> dict:
        from .spacetime import render
        return render(self.draw())


@register("spacetime", needs=lambda k, ctx: [Key("simulation", k.params)])
def _spacetime(k, ctx, values):
    return SpaceTime(k, ctx.scene, values[ctx.needs(k)[0]])
