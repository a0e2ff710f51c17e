"""Scene files: one TOML file describes a problem and the outputs wanted (docs/scenes.md).

:func:`load_scene` reads a file with :mod:`tomllib`, checks every key against the schema below and
returns a frozen :class:`Scene` with exact inputs (``fractions.Fraction``). Numbers are written as
strings ("1/8", "3", "0.125" – decimals are read exactly) or TOML integers; TOML floats are
rejected, because a binary float such as 0.1 is not the number the user typed. Every problem is
reported as one :class:`~pdcouple.symbolic.errors.InputError` whose text reads
``FILE: [section] key = value RULE``. A scene is a set of problems of the model
(:mod:`pdcouple.model`: one per boundary condition) crossed with methods, δ and m; geometry is
checked with :func:`pdcouple.model.geometry` for every combination the scene asks for (section
5.1, eq. 30), so a scene that loads can run. The words are those of the CLI
(:mod:`pdcouple.symbolic.vocabulary`): ``right`` is ``neumann`` (alias of ``mixed``) or
``dirichlet``; ``[methods] variant`` (alias ``mscm_variant``) is a variant, the rule ``paper`` or
a table by m; ``use`` may include ``FDM``. ``[dynamics]`` (waves, docs/dynamics.md) is read by
:mod:`pdcouple.dynamics.section`; a scene asking only for its outputs needs no ``[load]``. ``[adapt]``
(docs/adaptivity.md) is read by :mod:`pdcouple.adapt.section`: a scene asking for its outputs gives
no patches, adapt places them.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str

from . import model
from . import stiffness
from .scene_reading import Checker, read, show
from .adapt import section as adapt_section
from .dynamics import section as dyn_section
from .vocabulary import FIELDS, OUTPUTS, field_of

BC_NAMES = dict(words.BC_ALIASES)

# section → key → (kind, required): the key names and which are required (_check_keys); values are checked where they are read.
SCHEMA = {
    "": {"title": ("str", False)},
    "bar": {"length": ("rational", True), "E": ("str", False)},
    "load": {"solution": ("str_or_bc_table", False), "body_force": ("str", False), "traction": ("rational", False),
             "left_value": ("rational", False), "right_value": ("rational", False)},
    "boundary": {"right": ("bc_list", True)},
    "nonlocal": {"a": ("rational", False), "b": ("rational", False), "patches": ("patch_list", False),
                 "delta": ("rational_list", True), "m": ("int_list", True)},
    "methods": {"use": ("method_list", False), "variant": ("variant_rule", False),
                "mscm_variant": ("variant_rule", False), "arithmetic": ("str", False),
                "delta_method": ("str", False), "reference": ("str", False)},
    "output": {"want": ("output_list", True)},
    "study": {"fixed_m": ("int", False), "fixed_delta": ("rational", False)},
    "kappa": {"c": ("rational_list", False), "c_min": ("rational", False), "c_max": ("rational", False),
              "count": ("int", False), "use": ("method_list", False)},
    "conditioning": {"dense_max": ("int", False), "m": ("int_list", False)},
    "dynamics": {k: ("checked in pdcouple.dynamics.section", False) for k in dyn_section.KEYS},
    "stiffness": {k: ("checked in pdcouple.stiffness", False) for k in stiffness.KEYS},
    "adapt": {k: ("checked in pdcouple.adapt.section", False) for k in adapt_section.KEYS},
}


@dataclass(frozen=True)
class Scene:
    """A scene: its problems (one per boundary condition) × methods × δ × m, and the outputs wanted."""

    path: str
    title: str
    problems: tuple[model.Problem, ...]
    deltas: tuple[Fraction, ...]
    ms: tuple[int, ...]
    methods: tuple[str, ...]
    variants: object
    options: model.SolverOptions
    outputs: tuple[str, ...]
    fixed_m: int
    fixed_delta: Fraction
    kappa_c: tuple[Fraction, ...] = ()
    kappa_methods: tuple[str, ...] = ()
    dense_max: int = 3000
    conditioning_ms: tuple[int, ...] = ()
    dynamics: dyn_section.Dynamics = dyn_section.Dynamics()
    adapt: adapt_section.Adapt = adapt_section.Adapt()
    raw: dict = field(default_factory=dict, compare=False, hash=False, repr=False)

    @property
    def length(self) -> Fraction:
        return self.problems[0].length

    @property
    def E(self) -> Fraction:
        return self.problems[0].E

    @property
    def a(self) -> Fraction:
        return self.problems[0].patch.a

    @property
    def b(self) -> Fraction:
        return self.problems[0].patch.b

    @property
    def arithmetic(self) -> str:
        return self.options.arithmetic

    def variant(self, method: str, m: int) -> str | None:
        """The MSCM discretization for this m (``variant``); None for the other methods."""
        return words.variant_for(method, m, self.variants)

    def problem(self, bc: str, solution: str) -> model.Problem:
        base = next((p for p in self.problems if p.bc == bc), self.problems[0])
        return replace(base, bc=bc, solution=solution)

    def discretization(self, method: str, delta: Fraction, m: int, kappa_factor=Fraction(1)) -> model.Discretization:
        return model.Discretization(method=method, delta=delta, m=m, variant=self.variant(method, m),
                                    kappa_factor=kappa_factor)

    def polynomial(self, problem: model.Problem) -> bool:
        """Whether v_max has a closed form (section 3.2): a polynomial manufactured solution, constant E."""
        from .loads import manufactured_solution
        if problem.given_load or problem.constant_E is None:
            return False
        return manufactured_solution(problem.solution, problem.E).has_modeling_error


def _check_keys(check: Checker, data: dict) -> None:
    for top, value in data.items():
        if isinstance(value, dict):
            if top not in SCHEMA or not top:
                check.fail("", f"[{top}]", None, f"is not a known section; sections are "
                                                 f"{', '.join('[' + s + ']' for s in SCHEMA if s)}")
            section, items = top, value.items()
        else:
            section, items = "", [(top, value)]
        for key, _ in items:
            if key not in SCHEMA[section]:
                known = ", ".join(SCHEMA[section])
                check.fail(section, key, None, f"is not a known key of [{section}]; known keys: {known}"
                           if section else "is not a known top-level key (a table header is missing?)")
    for section, keys in SCHEMA.items():
        for key, (_, required) in keys.items():
            if required and key not in data.get(section, {}):
                check.fail(section, key, None, f"is required in [{section}]")


def _solutions(check: Checker, load: dict, problems_bc: list[str], E, length: Fraction) -> list[tuple]:
    """(bc, problem fields) per boundary condition: a manufactured solution, or a given load
    (docs/discretization.md: f_b, the traction g for a Neumann end, default 0, and u(0) = u(ℓ) = 0)."""
    has_solution, has_force = "solution" in load, "body_force" in load
    if has_solution == has_force:
        check.fail("load", "solution", load.get("solution"), "or body_force: give exactly one of them")
    if has_solution:
        for key in ("traction", "left_value", "right_value"):
            if key in load:
                check.fail("load", key, load[key], "is taken from the manufactured solution; remove it or "
                                                    "use body_force instead of solution")
        value = load["solution"]
        if isinstance(value, dict):
            keyed = {}
            for key in value:
                if key not in BC_NAMES:
                    check.fail("load", f"solution.{key}", value[key], "must be keyed by neumann or dirichlet")
                keyed[BC_NAMES[key]] = value[key]
            texts = {}
            for bc in problems_bc:
                if bc not in keyed:
                    check.fail("load", "solution", value, f"needs an entry for {words.right_end(bc)}")
                texts[bc] = keyed[bc]
        else:
            texts = {bc: value for bc in problems_bc}
        for bc, text in texts.items():
            if not isinstance(text, str):
                check.fail("load", "solution", text, "must be a string such as \"x**4\"")
        from .loads import manufactured_solution
        for bc, text in texts.items():
            try:
                manufactured_solution(text, E, length)
            except InputError as exc:
                check.fail("load", "solution", text, exc.rule)
        return [(bc, {"solution": text}) for bc, text in texts.items()]
    force = load["body_force"]
    if not isinstance(force, str):
        check.fail("load", "body_force", force, "must be a string such as \"-12*x**2\"")
    if "traction" in load and "mixed" not in problems_bc:
        check.fail("load", "traction", load["traction"], "applies to a Neumann right end only")
    for key in ("left_value", "right_value"):
        if key in load and check.rational("load", key, load[key]) != 0:
            check.fail("load", key, load[key], "must be 0: a given load has u(0) = 0 and, at a Dirichlet end, "
                                               "u(ℓ) = 0")
    if "right_value" in load and "dirichlet" not in problems_bc:
        check.fail("load", "right_value", load["right_value"], "applies to a Dirichlet right end only")
    from .loads import given_load
    try:
        given_load(force, length)
    except InputError as exc:
        check.fail("load", "body_force", force, exc.rule)
    traction = check.rational("load", "traction", load.get("traction", "0"))
    return [(bc, {"body_force": force, "solution": None, "traction": traction if bc == "mixed" else Fraction(0)})
            for bc in problems_bc]


def _patches(check: Checker, nonlocal_: dict, length: Fraction) -> tuple[model.Patch, ...]:
    """[nonlocal] a and b (one patch) or patches = [["a1", "b1"], …] (docs/discretization.md), not both."""
    if "patches" in nonlocal_:
        if "a" in nonlocal_ or "b" in nonlocal_:
            check.fail("nonlocal", "patches", nonlocal_["patches"], "and a, b exclude each other: give one")
        value = nonlocal_["patches"]
        if not isinstance(value, list) or not value or not all(isinstance(v, list) and len(v) == 2 for v in value):
            check.fail("nonlocal", "patches", value, "must be a non-empty list of [a, b] pairs, e.g. "
                                                     "[[\"1/2\", \"1\"], [\"2\", \"5/2\"]]")
        pairs = [(check.rational("nonlocal", "patches", pa), check.rational("nonlocal", "patches", pb))
                 for pa, pb in value]
    else:
        for key in ("a", "b"):
            if key not in nonlocal_:
                check.fail("nonlocal", key, None, "is required in [nonlocal] (or give patches)")
        pairs = [(check.rational("nonlocal", "a", nonlocal_["a"]), check.rational("nonlocal", "b", nonlocal_["b"]))]
        a, b = pairs[0]
        if not 0 < a < b < length:
            check.fail("nonlocal", "a" if not 0 < a < length else "b", nonlocal_["a" if not 0 < a < length else "b"],
                       f"must satisfy 0 < a < b < ℓ = {fraction_str(length)}")
    return tuple(model.Patch(a=a, b=b) for a, b in pairs)


def _modulus(check: Checker, value, length: Fraction):
    """[bar] E: a positive rational, or an expression E(x) positive and finite on the closed bar."""
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if isinstance(value, float):
        check.rational("bar", "E", value)
    if not isinstance(value, str):
        check.fail("bar", "E", value, "must be a string such as \"1\" or \"1 + x/4\"")
    try:
        return model.make_problem(length=length, E=value).E
    except InputError as exc:
        check.fail("bar", "E", value, exc.rule)


def _variant_rule(check: Checker, key: str, value):
    """A variant or rule name (``paper``), or a table {m: variant, default: variant}."""
    allowed = words.VARIANTS + tuple(words.VARIANT_RULES)
    if isinstance(value, str):
        return check.choice("methods", key, value, allowed)
    if not isinstance(value, dict):
        check.fail("methods", key, value, "must be \"text\", \"published\", \"paper\" or a table such as "
                                          "{ \"2\" = \"text\", default = \"published\" }")
    rule = []
    for m, item in value.items():
        if m != "default" and not (m.isascii() and m.isdigit() and str(int(m)) == m and 1 <= int(m) <= model.MAX_M):
            check.fail("methods", f"{key}.{m}", item, "keys must be values of m written plainly, such as \"4\", "
                                                      "or default")
        rule.append((m, check.choice("methods", f"{key}.{m}", item, allowed)))
    return tuple(rule)


def _kappa_values(check: Checker, kappa: dict) -> tuple[Fraction, ...]:
    if "c" in kappa:
        for key in ("c_min", "c_max", "count"):
            if key in kappa:
                check.fail("kappa", key, kappa[key], "cannot be combined with c (give a list or a range)")
        return tuple(check.listed("kappa", "c", kappa["c"], check.rational))
    lo = check.rational("kappa", "c_min", kappa.get("c_min", "-2"))
    hi = check.rational("kappa", "c_max", kappa.get("c_max", "2"))
    count = check.integer("kappa", "count", kappa.get("count", 41))
    if hi <= lo or count < 2:
        check.fail("kappa", "c_max", kappa.get("c_max", "2"), f"must exceed c_min = {fraction_str(lo)} with count ≥ 2")
    return tuple(lo + (hi - lo) * i / (count - 1) for i in range(count))


def _check_geometry(check: Checker, scene: Scene) -> None:
    """Rules of section 5.1 for every (method, δ, m, problem) used (:func:`pdcouple.model.geometry`)."""
    methods = set(scene.methods) | set(scene.kappa_methods if "kappa_study" in scene.outputs or "fig14" in
                                       scene.outputs else ())
    for delta in scene.deltas:
        for m in sorted(set(scene.ms) | set(scene.conditioning_ms)):
            for method in sorted(methods | {"FDM"}):
                for problem in scene.problems:
                    try:
                        model.geometry(problem, scene.discretization(method, delta, m), scene.options)
                    except InputError as exc:
                        name = field_of(exc.argument)
                        section, key = FIELDS[name][1:] if name else ("nonlocal", "delta")
                        check.fail(section, key, show(scene.raw.get(section, {}).get(key)),
                                   f"(with δ = {fraction_str(delta)}, m = {m}, {method}, {problem.right}): {exc.rule}")


def _options(check: Checker, methods: dict) -> model.SolverOptions:
    values = {}
    for key, default in (("arithmetic", "float64"), ("delta_method", "stable"), ("reference", "FDM")):
        text = methods.get(key, default)
        if not isinstance(text, str):
            check.fail("methods", key, text, "must be a string")
        values[key] = text
    try:
        return model.make_options(**values)
    except InputError as exc:
        key = exc.argument if exc.argument in values else "delta_method"
        check.fail("methods", key, values[key], exc.rule)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; raise InputError naming the file, the key and the rule."""
    path = str(path)
    check = Checker(path)
    data = read(path)
    _check_keys(check, data)
    bar, load, nonlocal_, methods = data["bar"], data.get("load", {}), data["nonlocal"], data.get("methods", {})
    title = data.get("title", Path(path).stem)
    if not isinstance(title, str):
        check.fail("", "title", title, "must be a string")
    length = check.rational("bar", "length", bar["length"])
    if length <= 0:
        check.fail("bar", "length", bar.get("length"), "must be positive")
    E = _modulus(check, bar.get("E", "1"), length)
    wants = check.listed("output", "want", data["output"]["want"],
                         lambda s, k, v: check.choice(s, k, v, OUTPUTS), strict=True)
    adapting = adapt_section.asked(wants)
    if adapting:
        adapt_section.refuse_patches(check, nonlocal_)
    patches = () if adapting else _patches(check, nonlocal_, length)
    deltas = check.listed("nonlocal", "delta", nonlocal_["delta"], check.rational)
    if any(d <= 0 for d in deltas):
        check.fail("nonlocal", "delta", nonlocal_["delta"], "must be positive")
    ms = check.listed("nonlocal", "m", nonlocal_["m"], check.integer)
    rights = check.listed("boundary", "right", data["boundary"]["right"],
                          lambda s, k, v: check.choice(s, k, v, tuple(BC_NAMES)))
    bcs = list(dict.fromkeys(BC_NAMES[r] for r in rights))
    if load:
        pairs = _solutions(check, load, bcs, E, length)
    elif set(wants) <= set(dyn_section.OUTPUTS):    # free waves: the load is not used
        pairs = [(bc, {"solution": "0"}) for bc in bcs]
    else:
        check.fail("load", "solution", None, "or body_force is required in [load]")
    problems = tuple(model.Problem(length=length, bc=bc, E=E, patches=patches, **fields)
                     for bc, fields in pairs)
    use = check.listed("methods", "use", methods.get("use", list(words.COUPLINGS)),
                       lambda s, k, v: check.choice(s, k, v, words.METHODS), strict=True)
    if "variant" in methods and "mscm_variant" in methods:
        check.fail("methods", "mscm_variant", methods["mscm_variant"], "is the older name of variant: give one of them")
    variant_key = "mscm_variant" if "mscm_variant" in methods else "variant"
    variants = _variant_rule(check, variant_key, methods.get(variant_key, "text"))
    options = _options(check, methods)
    if options.arithmetic == "exact":
        from .loads import check_exact
        for problem in problems:
            try:
                check_exact(problem, "solution")
            except InputError as exc:
                what = f"u = {problem.solution}" if problem.solution else f"f_b = {problem.body_force}"
                check.fail("methods", "arithmetic", options.arithmetic, f"cannot be used with {what}: {exc.rule}")
    study, kappa, cond = data.get("study", {}), data.get("kappa", {}), data.get("conditioning", {})
    fixed_m = check.integer("study", "fixed_m", study.get("fixed_m", ms[0]))
    fixed_delta = check.rational("study", "fixed_delta", study.get("fixed_delta", fraction_str(deltas[0])))
    couplings = [u for u in use if u in words.COUPLINGS]
    studied = kappa.get("use", [u for u in couplings if u != "VHCM"] or couplings)
    kappa_methods = check.listed("kappa", "use", studied, lambda s, k, v: check.choice(s, k, v, words.COUPLINGS),
                                 strict="use" in kappa) if studied or "use" in kappa else []   # FDM only: none
    scene = Scene(path=path, title=title, problems=problems, deltas=tuple(dict.fromkeys(deltas)),
                  ms=tuple(dict.fromkeys(ms)), methods=tuple(dict.fromkeys(use)), variants=variants,
                  options=options, outputs=tuple(dict.fromkeys(wants)), fixed_m=fixed_m, fixed_delta=fixed_delta,
                  kappa_c=_kappa_values(check, kappa), kappa_methods=tuple(dict.fromkeys(kappa_methods)),
                  dense_max=check.integer("conditioning", "dense_max", cond.get("dense_max", 3000)),
                  conditioning_ms=tuple(check.listed("conditioning", "m", cond.get("m", ms), check.integer)),
                  dynamics=dyn_section.parse_section(check, data.get("dynamics", {})),
                  adapt=adapt_section.parse_section(check, data.get("adapt", {})), raw=data)
    if fixed_m not in scene.ms:
        check.fail("study", "fixed_m", fixed_m, f"must be one of [nonlocal] m = {show(list(scene.ms))}")
    if fixed_delta not in scene.deltas:
        check.fail("study", "fixed_delta", study.get("fixed_delta"),
                   f"must be one of [nonlocal] delta = {show([fraction_str(d) for d in scene.deltas])}")
    if adapting:
        adapt_section.check_scene(check, scene)
    else:
        _check_geometry(check, scene)
    dyn_section.check_scene(check, scene, scene.dynamics)
    if not adapting:      # the stiffness drop sits in the scene's patch; an adapt scene gives none
        stiffness.parse_section(scene, data.get("stiffness", {}))
    return scene
