"""``pdcouple codegen``: write, check or show the generated assembly modules (``symbolic.codegen``).

* ``pdcouple codegen`` writes the committed modules (FDM, and every method and variant for
  m = 1..8) under numeric/_generated — only in a source checkout (numeric/_generated inside a tree
  whose pyproject.toml names pdcouple); an installed package is refused in one line.
* ``pdcouple codegen --check`` regenerates them in memory and exits 1 when any committed module is
  missing, stale, corrupt or unexpected.
* ``pdcouple codegen show --method M --bc B --m K --variant V`` prints the module source for those
  inputs (refused by :func:`symbolic.codegen.check_generation` when it would take too long).

``--json`` prints one JSON object instead of text. Entry points: :func:`add_codegen_arguments`,
:func:`run_codegen`.
"""
from __future__ import annotations

import argparse
import json
import sys

from pdcouple.symbolic import vocabulary as words
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.numbers import parse_int

DEFAULTS = {"method": "MSCM", "bc": "mixed", "m": "2", "variant": "text"}


def add_codegen_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The flags of ``pdcouple codegen`` on ``parser`` (a subparser)."""
    parser.add_argument("action", nargs="?", choices=("write", "show"), default="write",
                        help="write: regenerate the committed modules under numeric/_generated (source checkout "
                             "only); show: print the module for --method/--bc/--m/--variant (default %(default)s)")
    parser.add_argument("--check", action="store_true",
                        help="with write: change nothing, exit 1 when a committed module is missing, stale or "
                             "corrupt (default off)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object: {stale, problems, ok} for --check, {written, directory} for "
                             "write, {method, bc, m, variant, signature, source} for show (default off)")
    parser.add_argument("--method", default=DEFAULTS["method"],
                        help=f"show: coupling method, one of {', '.join(words.METHODS)} (default %(default)s)")
    parser.add_argument("--bc", default=DEFAULTS["bc"],
                        help=f"show: boundary conditions, one of {', '.join(words.BCS)} (default %(default)s)")
    parser.add_argument("--m", default=DEFAULTS["m"],
                        help="show: m = δ/h, an integer ≥ 1; large m are refused when generation would take too "
                             "long (default %(default)s)")
    parser.add_argument("--variant", default=DEFAULTS["variant"],
                        help=f"show: MSCM discretization, one of {', '.join(words.VARIANTS)}; ignored by the other "
                             "methods (default %(default)s)")
    return parser


def _emit(args, payload: dict, text: str) -> None:
    print(json.dumps(payload) if args.json else text)


def _show(args) -> int:
    from pdcouple.symbolic import codegen
    from pdcouple.symbolic.provenance import canonical_inputs
    method = words.choose(args.method, words.METHODS, "--method")
    bc = words.choose(args.bc, words.BCS, "--bc", words.BC_ALIASES)
    variant = words.choose(args.variant, words.VARIANTS, "--variant")
    m = parse_int(args.m, "--m", minimum=1)
    codegen.check_generation(method, m, argument="--m")
    method, bc, variant, m = canonical_inputs(method, bc, m, variant)
    source = codegen.generate(method, bc, m, variant)
    sig = codegen.signature(codegen.build_layout(method, bc, m, variant))
    if args.json:
        print(json.dumps({"method": method, "bc": bc, "m": m, "variant": variant, "signature": sig,
                          "source": source}))
    else:
        print(source, end="")
    return 0


def _check(args) -> int:
    from pdcouple.symbolic import codegen
    problems = codegen.check_shipped()
    stale = [p.split(" ", 1)[1] for p in problems]
    if args.json:
        print(json.dumps({"stale": stale, "problems": problems, "ok": not problems}))
    else:
        for line in problems:
            print(line)
        if problems:
            print(f"{len(problems)} generated module(s) out of date: run `pdcouple codegen`", file=sys.stderr)
        else:
            print("generated modules are up to date")
    return 1 if problems else 0


def _write(args) -> int:
    from pdcouple.symbolic import codegen
    if not codegen.source_checkout():
        raise InputError("codegen", f"{codegen.SHIPPED_DIR} is not in a source checkout (no pyproject.toml naming "
                                    "pdcouple next to numeric/); installed kernels are not rewritten")
    written = codegen.write_shipped()
    _emit(args, {"written": [p.name for p in written], "directory": str(codegen.SHIPPED_DIR)},
          f"wrote {len(written)} module(s) under {codegen.SHIPPED_DIR}")
    return 0


def run_codegen(args) -> int:
    """Run ``pdcouple codegen`` with parsed ``args``; returns the exit status (InputError propagates)."""
    if args.action == "show":
        if args.check:
            raise InputError("--check", "applies to write, not to show")
        return _show(args)
    if args.check:
        return _check(args)
    return _write(args)
