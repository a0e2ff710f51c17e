"""``pdcouple run SCENE.toml``: run a scene's graph, print JSON or Markdown, write files under --out.

:func:`add_run_arguments` adds the arguments to an argparse parser; :func:`run_scene_command`
runs. ``--json`` prints one JSON object ``{"scene", "results", "computed", "total_seconds"}``;
otherwise Markdown tables (Table 1–3 in the paper's layout when Δ_max, v_max and E_r are asked
for). ``--out DIR`` writes ``SCENE.json``, ``SCENE_NAME.md`` and ``SCENE_NAME.csv`` per table output
(SCENE is the file's stem, ``SCENE_table.md`` the Table 1–3 layout) and ``FIG.png`` / ``FIG.pdf``
per figure; every file is written to a temporary name and moved into
place with ``os.replace`` only after the whole run succeeded, so an error leaves no file behind.
Errors are :class:`~symbolic.errors.InputError` (one line, exit status 2, printed by the CLI).
"""
from __future__ import annotations

import csv
import io
import json
import os
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import fraction_str

from .scenes import FIGURES, load_scene


def add_run_arguments(parser) -> None:
    parser.add_argument("scene", help="scene file (TOML), see docs/scenes.md")
    parser.add_argument("--json", action="store_true", help="print one JSON object with results and `computed`")
    parser.add_argument("--out", default=None, help="directory for figures (PNG, PDF) and tables (Markdown, CSV)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _num(value):
    if isinstance(value, Fraction):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return str(value)


def _exact(value) -> str | None:
    if isinstance(value, Fraction):
        return fraction_str(value)
    return None


def _case_fields(k) -> dict:
    label = k.label()
    label.pop("product")
    if label.get("solution") is not None:
        label["right"] = "neumann" if label.get("bc") == "mixed" else "dirichlet"
    return label


def _record(name: str, k, value) -> dict:
    rec = _case_fields(k)
    if name in ("solution", "delta", "delta_max"):
        rec |= {"h": float(value.case.h), "dofs": value.dofs, "delta_max": _num(value.delta_max),
                "x_at_delta_max": float(value.x_at_delta_max), "max_error": _num(value.max_error)}
        if _exact(value.delta_max) is not None:
            rec |= {"delta_max_exact": _exact(value.delta_max), "max_error_exact": _exact(value.max_error)}
        if name == "delta":
            rec |= {"x": [float(t) for t in value.x], "delta": [float(t) for t in value.delta]}
        if name == "solution":
            rec |= {"x": [float(t) for t in value.x], "u": [float(t) for t in value.u_cm]}
        return rec
    if name == "v_max":
        return rec | {"v_max": _num(value.v_max), "v_max_exact": str(value.v_max), "x_max": _num(value.x_max)}
    if name == "relative_error":
        return rec | {"relative_error": value["value"]} | ({"relative_error_exact": value["exact"]}
                                                           if "exact" in value else {})
    if name == "generated_code":
        return rec | {"source": value}
    if name in FIGURES:
        return rec | {"files": []}
    return rec | value


def _with_inputs(runner, name: str, pairs) -> list[dict]:
    """Records; relative_error records also carry the Δ_max and v_max they came from."""
    out = []
    for k, value in pairs:
        rec = _record(name, k, value)
        if name == "relative_error":
            solved, me = (runner.values[n] for n in runner.builders.needs(k))
            rec |= {"delta_max": _num(solved.delta_max), "v_max": _num(me.v_max), "v_max_exact": str(me.v_max)}
        out.append(rec)
    return out


def _fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.7f}" if 1e-6 <= abs(value) < 1e3 or value == 0 else f"{value:.4e}"
    return str(value)


def _markdown(header: list[str], rows: list[list]) -> str:
    cells = [[_fmt(c) for c in row] for row in rows]
    line = lambda r: "| " + " | ".join(r) + " |"
    return "\n".join([line(header), "|" + "|".join("---" for _ in header) + "|"] + [line(r) for r in cells])


def paper_table(scene, results: dict) -> str:
    """Tables 1–3 of the paper: per (δ, m) Δ_max and E_r per method, and v_max per δ."""
    from pdcouple.symbolic.modeling_error import horizon_of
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
                      f"b = {fraction_str(scene.b)}, ℓ = {fraction_str(scene.length)}\n\n" + _markdown(header, rows))
    return "\n\n".join(blocks)


def _study_markdown(name: str, records: list[dict]) -> str:
    parts = []
    for rec in records:
        rows = rec.get("rows", [])
        head = {k: v for k, v in rec.items() if k not in ("rows", "growth_exponent_in_h") and not isinstance(v, dict)}
        parts.append("#### " + ", ".join(f"{k} = {_fmt(v)}" for k, v in head.items()))
        if rows:
            cols = list(dict.fromkeys(c for row in rows for c in row))
            parts.append(_markdown(cols, [[row.get(c) for c in cols] for row in rows]))
        if "growth_exponent_in_h" in rec:
            exps = rec["growth_exponent_in_h"]
            parts.append(_markdown(["method", "p (as written)", "p (equilibrated)"],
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
            out[name] = _markdown(["method", "right", "δ", "m", "nodes", "Δ_max"],
                                  [[r["method"], r["right"], r["delta"], r["m"], len(r["x"]), r["delta_max"]]
                                   for r in records]) + "\n\n(arrays: use --json or --out)"
        elif name == "generated_code":
            out[name] = "\n\n".join(f"#### {r['method']} {r['variant']} {r['bc']} m = {r['m']}\n\n```python\n"
                                    f"{r['source']}```" for r in records)
        elif name in FIGURES:
            files = [f for r in records for f in r["files"]]
            out[name] = f"{name}: " + (", ".join(files) if files else "rendered (use --out DIR to write PNG and PDF)")
        else:
            out[name] = _study_markdown(name, records)
    return out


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


def _write_all(directory: Path, files: dict[str, bytes]) -> list[str]:
    """Write every file to a temporary name first, then os.replace them all into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    staged = []
    try:
        for name, data in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=directory)
            staged.append((tmp, directory / name))
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
    except BaseException:
        for tmp, _ in staged:
            Path(tmp).unlink(missing_ok=True)
        raise
    for tmp, final in staged:
        os.replace(tmp, final)
    return [str(final) for _, final in staged]


def run_scene(path: str, progress: bool = False) -> tuple:
    """Load and run a scene: (scene, runner, {output: records}); figures keep their bytes in runner.values."""
    from .graph import Runner
    scene = load_scene(path)
    runner = Runner(scene, progress=progress)
    start = time.perf_counter()
    raw = runner.run()
    runner.total_seconds = time.perf_counter() - start
    return scene, runner, {name: _with_inputs(runner, name, pairs) for name, pairs in raw.items()}


def run_scene_command(args) -> int:
    progress = not args.quiet and sys.stderr.isatty()
    scene, runner, results = run_scene(args.scene, progress)
    files: dict[str, bytes] = {}
    stem = Path(scene.path).stem
    if args.out:
        for name in scene.outputs:
            if name in FIGURES:
                value = runner.values[runner.requested[name][0]]
                for fmt in ("png", "pdf"):
                    files[f"{name}.{fmt}"] = value[fmt]
                results[name][0]["files"] = [str(Path(args.out) / f"{name}.{fmt}") for fmt in ("png", "pdf")]
        for name, text in markdown_sections(scene, results).items():
            if name not in FIGURES:
                files[f"{stem}_{name}.md"] = (text + "\n").encode()
        for name, records in results.items():
            if name not in FIGURES and name != "generated_code":
                files[f"{stem}_{name}.csv"] = _csv(records).encode()
        for rec in results.get("generated_code", []):
            files[f"{rec['method'].lower()}_{rec['variant']}_{rec['bc']}_m{rec['m']}.py"] = rec["source"].encode()
    document = {"scene": scene.path, "title": scene.title, "outputs": list(scene.outputs), "results": results,
                "computed": runner.computed, "total_seconds": runner.total_seconds}
    if args.out:
        files[f"{stem}.json"] = json.dumps(document, indent=1).encode()
        try:
            _write_all(Path(args.out), files)
        except OSError as exc:
            raise InputError("--out", f"cannot write under {args.out}: {exc.strerror}") from None
    if args.json:
        print(json.dumps(document))
    elif not args.quiet or not args.out:
        print("\n\n".join(markdown_sections(scene, results).values()))
    return 0
