"""``pdcouple run SCENE.toml``: run a scene's graph, print JSON or Markdown, write files under --out.

:func:`run_scene_command` runs the command (its arguments are declared in :mod:`pdcouple.cli`). ``--json`` prints one JSON object ``{"scene", "results", "computed", "total_seconds"}``;
otherwise Markdown tables (Table 1–3 in the paper's layout when Δ_max, v_max and E_r are asked
for). ``--out DIR`` writes ``SCENE.json``, ``SCENE_NAME.md`` and ``SCENE_NAME.csv`` per table output
(SCENE is the file's stem, ``SCENE_table.md`` the Table 1–3 layout) and ``FIG.png`` / ``FIG.pdf``
per figure (``spacetime_METHOD_deltaD_mM.png`` / ``.pdf`` per simulation of the output
``spacetime``, ``adapt_METHOD[_VARIANT]_BC.png`` / ``.pdf`` per run of the output ``adapt_figure``), through :func:`pdcouple.publish.publish` only after the whole run succeeded (staged,
checked, rolled back on failure: a failed run leaves no partial result). Figures are drawn only
when they are written. Errors are :class:`~pdcouple.symbolic.errors.InputError` (one line, exit
status 2, printed by the CLI); a scene whose ``adapt`` tolerance cannot be met exits 3 with the
reason on stderr, its results written, as ``pdcouple adapt`` does.
"""
from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.numbers import fraction_str

from .kinds import relative_error
from .records import case_record, check_finite, fmt, markdown, validity_note
from .scenes import load_scene
from .stiffness import markdown_table as stiffness_table
from .vocabulary import FIGURES

DRAWN = ("spacetime", "adapt_figure")      # one figure per product, each with its own file stem


def _num(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return str(value)


def _label(k) -> dict:
    label = k.label()
    label.pop("product")
    if label.get("bc") is not None:
        label["right"] = words.right_end(label["bc"])
    return label


def _record(runner, name: str, k, value) -> dict:
    """The record of one output product; case outputs share :func:`pdcouple.records.case_record`."""
    if name in ("solution", "delta", "delta_max"):
        return case_record(value, profile=name if name != "delta_max" else None)
    if name == "relative_error":
        solved, me = value
        return case_record(solved, me, relative_error(solved.delta_max, me.v_max) if me is not None else None)
    rec = _label(k)
    if name == "v_max":
        return check_finite(rec | {"v_max": _num(value.v_max), "v_max_exact": str(value.v_max),
                                   "x_max": _num(value.x_max)})
    if name == "generated_code":
        return rec | {"source": value}
    if name in FIGURES or name in DRAWN:
        return rec | {"files": []}
    if name in ("reflection", "adapt"):  # exactly a line of `pdcouple reflect --json`, `pdcouple adapt --json`
        return check_finite(dict(value))
    return check_finite(rec | value)


def paper_table(scene, results: dict) -> str:
    """Tables 1–3 of the paper: per (δ, m) Δ_max and E_r per method, and v_max per δ."""
    horizon_of = words.horizon_of
    dmax, rel, vmax = {}, {}, {}
    for rec in results.get("delta_max", []) + results.get("relative_error", []):
        dmax[(rec["right"], rec["delta"], rec["m"], rec["method"])] = rec["delta_max"]
    for rec in results.get("relative_error", []):
        rel[(rec["right"], rec["delta"], rec["m"], rec["method"])] = rec["relative_error"]
        vmax[(rec["right"], rec["delta"], horizon_of(rec["method"]))] = rec["v_max"]
    for rec in results.get("v_max", []):
        vmax[(rec["right"], rec["delta"], rec["horizon"])] = rec["v_max"]
    methods = scene.methods
    blocks = []
    for p in scene.problems:
        header = ["δ", "m"] + [f"Δ_max {m}" for m in methods] + ([f"E_r {m}" for m in methods] if rel else [])
        if not dmax:
            header = ["δ", ""] + [f"v_max {m}" for m in methods]
        rows = []
        for d in scene.deltas:
            ds = fraction_str(d)
            for m in scene.ms if dmax else ():
                rows.append([ds, m] + [dmax.get((p.right, ds, m, me)) for me in methods]
                            + ([rel.get((p.right, ds, m, me)) for me in methods] if rel else []))
            if vmax:
                rows.append([ds, "v_max"] + [vmax.get((p.right, ds, horizon_of(me)))
                                             for me in methods] + ([None] * len(methods) if rel else []))
        blocks.append(f"### {scene.title}: {p.right} right end, u = {p.solution}, a = {fraction_str(scene.a)}, "
                      f"b = {fraction_str(scene.b)}, ℓ = {fraction_str(scene.length)}\n\n" + markdown(header, rows))
    if rel:
        blocks.append("E_r = |Δ_max − v_max| / |v_max| (eq. 67) with the exact v_max; the paper divides by v_max "
                      "rounded to 7 decimals, so its printed E_r can differ in the last digits.")
    records = results.get("delta_max", []) + results.get("relative_error", [])
    return "\n\n".join(blocks) + validity_note(records)


def _study_tables(name: str, records: list[dict]) -> str:
    parts = []
    for rec in records:
        rows = rec.get("rows", [])
        head = {k: v for k, v in rec.items() if k not in ("rows", "growth_exponent_in_h") and not isinstance(v, dict)}
        parts.append("#### " + ", ".join(f"{k} = {fmt(v) if v is not None else 'n/a'}" for k, v in head.items()))
        if rows:
            cols = list(dict.fromkeys(c for row in rows for c in row))
            parts.append(markdown(cols, [[row.get(c) for c in cols] for row in rows]))
        if "growth_exponent_in_h" in rec:
            exps = rec["growth_exponent_in_h"]
            parts.append(markdown(["method", "p (as written)", "p (equilibrated)"],
                                   [[m, e["paper"], e["equilibrated"]] for m, e in exps.items()]))
    return "\n\n".join(parts)


def markdown_sections(scene, results: dict) -> dict[str, str]:
    out = {}
    if {"delta_max", "relative_error", "v_max"} & set(results):
        out["table"] = paper_table(scene, results)
    for name, records in results.items():
        if name in ("delta_max", "relative_error", "v_max"):
            continue
        if name in ("delta", "solution"):
            out[name] = markdown(["method", "right", "δ", "m", "nodes", "Δ_max", "converged"],
                                 [[r["method"], r["right"], r["delta"], r["m"], len(r["x"]), r["delta_max"],
                                   r["converged"]] for r in records]) + validity_note(records) + \
                "\n\n(arrays: use --json or --out)"
        elif name == "generated_code":
            out[name] = "\n\n".join(f"#### {r['method']} {r['variant']} {r['bc']} m = {r['m']}\n\n```python\n"
                                    f"{r['source']}```" for r in records)
        elif name == "stiffness_drop":
            out[name] = stiffness_table(records)
        elif name in ("energy", "reflection"):
            out[name] = _wave_table(name, records)
        elif name == "adapt":
            from .adapt.kinds import markdown_table as adapt_table
            out[name] = adapt_table(records)
        elif name in FIGURES or name in DRAWN:
            files = [f for r in records for f in r["files"]]
            out[name] = f"{name}: " + (", ".join(files) if files else "not drawn (use --out DIR to write PNG and PDF)")
        else:
            out[name] = _study_tables(name, records)
    return out


def _wave_table(name: str, records: list[dict]) -> str:
    """The energy budget per (method, δ, m), or R, T per θ as `pdcouple reflect` prints them."""
    if name == "reflection":
        return markdown(["method", "variant", "m", "δ", "W", "θ", "ω", "R", "T", "R + T − 1"],
                        [[r["method"], r["variant"], r["m"], r["delta"], r["width"], r["theta"], r["omega"], r["R"],
                          r["T"], r["balance"]] for r in records])
    return markdown(["method", "variant", "δ", "m", "Δt", "steps", "E_R/E_I", "⟨R⟩", "E_T/E_I", "⟨T⟩",
                     "energy excursion", "left in the patch"],
                    [[r["method"], r["variant"], r["delta"], r["m"], r["dt"], r["steps"], r["reflected_ratio"],
                      r["R_mean"], r["transmitted_ratio"], r["T_mean"], r["energy_excursion"], r["residual_amplitude"]]
                     for r in records]) + ("\n\n⟨R⟩, ⟨T⟩: R(θ), T(θ) of the frequency domain averaged over the packet's "
                                          "spectrum (docs/dynamics.md); E_R/E_I, E_T/E_I measured at t_end left and "
                                          "right of the patch. (Energy histories: use --json or --out.)")


def _csv(records: list[dict]) -> str:
    rows = []
    for rec in records:
        arrays = {k: v for k, v in rec.items() if isinstance(v, list) and v and not isinstance(v[0], dict)}
        nested = rec.get("rows") if isinstance(rec.get("rows"), list) else None
        base = {k: v for k, v in rec.items() if k not in arrays and k != "rows" and not isinstance(v, (dict, list))}
        if nested:
            rows.extend(base | row for row in nested)
        elif arrays:
            rows.extend(base | {k: arrays[k][i] for k in arrays} for i in range(len(next(iter(arrays.values())))))
        else:
            rows.append(base)
    cols = list(dict.fromkeys(c for row in rows for c in row))
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=cols, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def _csv_records(name: str, records: list[dict]) -> list[dict]:
    if name == "adapt":
        from .adapt.kinds import csv_records
        return csv_records(records)
    return records


def run_scene(path: str, progress: bool = False) -> tuple:
    """Load and run a scene: (scene, runner, {output: records}); figures are drawn on demand (``.render()``)."""
    return run_loaded(load_scene(path), progress)


def run_loaded(scene, progress: bool = False) -> tuple:
    """Run a loaded scene: (scene, runner, {output: records})."""
    from .graph import Runner
    runner = Runner(scene, progress=progress)
    raw = runner.run()
    return scene, runner, {name: [_record(runner, name, k, v) for k, v in pairs] for name, pairs in raw.items()}


def run_scene_command(args) -> int:
    progress = not args.quiet and sys.stderr.isatty()
    if args.out:
        from .publish import check_targets
        check_targets(Path(args.out), [])
    scene, runner, results = run_scene(args.scene, progress)
    files: dict[str, bytes] = {}
    stem = Path(scene.path).stem
    if args.out:
        for name in scene.outputs:
            if name in FIGURES:
                drawn = runner.values[runner.requested[name][0]].render()
                for kind in ("png", "pdf"):
                    files[f"{name}.{kind}"] = drawn[kind]
                results[name][0]["files"] = [str(Path(args.out) / f"{name}.{kind}") for kind in ("png", "pdf")]
            if name in DRAWN:
                for rec, k in zip(results[name], runner.requested[name]):
                    figure = runner.values[k]
                    drawn = figure.render()
                    for kind in ("png", "pdf"):
                        files[f"{figure.stem}.{kind}"] = drawn[kind]
                    rec["files"] = [str(Path(args.out) / f"{figure.stem}.{kind}") for kind in ("png", "pdf")]
        for name, text in markdown_sections(scene, results).items():
            if name not in FIGURES and name not in DRAWN:
                files[f"{stem}_{name}.md"] = (text + "\n").encode()
        for name, records in results.items():
            if name not in FIGURES and name not in DRAWN and name != "generated_code":
                files[f"{stem}_{name}.csv"] = _csv(_csv_records(name, records)).encode()
        for rec in results.get("generated_code", []):
            variant = f"_{rec['variant']}" if rec["variant"] else ""
            files[f"{rec['method'].lower()}{variant}_{rec['bc']}_m{rec['m']}.py"] = rec["source"].encode()
    document = {"scene": scene.path, "title": scene.title, "outputs": list(scene.outputs), "results": results,
                "computed": runner.computed, "total_seconds": runner.total_seconds}
    if args.out:
        files[f"{stem}.json"] = json.dumps(document, indent=1).encode()
        from .publish import publish
        publish(Path(args.out), files)
    if args.json:
        print(json.dumps(document, allow_nan=False))
    elif not args.quiet or not args.out:
        print("\n\n".join(markdown_sections(scene, results).values()))
    from .adapt.kinds import unmet
    for reason in unmet(runner):
        print(f"pdcouple: {Path(scene.path).name}: {reason}", file=sys.stderr)
    return 3 if unmet(runner) else 0
